"""Test article of the E-LISA rig: landing-gear shock absorber, tire-drum contact, surfaces.

Numba kernels on float64 parameter arrays (built by each parameter dataclass's ``as_array()``)
for the 0.1 ms co-simulation loop; see each module's docstring for the equations and sources.
The package re-exports each module's public names (its ``__all__``).
"""

from . import shock_absorber, surfaces, tire
from .shock_absorber import *  # noqa: F403
from .surfaces import *  # noqa: F403
from .tire import *  # noqa: F403

__all__ = [*shock_absorber.__all__, *surfaces.__all__, *tire.__all__]
