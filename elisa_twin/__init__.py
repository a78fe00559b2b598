"""elisa_twin: a digital twin of the E-LISA landing-gear iron bird (De Martin, Jacazio, Sorli, Aerospace 2022).

    import elisa_twin as et
    r = et.run("landing-dry-55")          # a Run: .signals (pyarrow), .summary, .events, .params
    r.plot().savefig("landing.png")       # the default views, no viewer needed
    r.save("runs/landing")                # the CLI's four files; et.Run.load("runs/landing")

`load_rig`, `load_scenario` and the analyses (`elisa_twin.analysis`) are the other entry points; the
`elisa-twin` command line is a thin layer over the same functions.
"""

from importlib import metadata as _metadata
from pathlib import Path as _Path

import actuators as _actuators
from actuators import numba_cache as _numba_cache

# before any kernel of this package is defined: its cache folder follows its sources and actuators' (numba_cache.py)
_numba_cache.configure(_Path(_actuators.__file__).parent, _Path(__file__).parent)

from .api import (Analysis, Run, Sweep, calibrate, capability, closed_loop, gear_response, load_rig, load_scenario,
                  margins, plot_signals, run, sweep, twin)

try:
    __version__ = _metadata.version("elisa-twin")
except _metadata.PackageNotFoundError:      # a checkout that is not installed
    __version__ = "0+unknown"

__all__ = ["run", "twin", "Run", "sweep", "Sweep", "calibrate", "load_rig", "load_scenario", "plot_signals", "Analysis", "margins",
           "closed_loop", "gear_response", "capability", "__version__"]

