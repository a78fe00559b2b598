"""The rig's actuators as compiled models: the electro-hydraulic HLA (hydraulics/) and the brake EMAs (ema/)."""

from pathlib import Path as _Path

from . import numba_cache as _numba_cache

_numba_cache.configure(_Path(__file__).parent)      # before its kernels are defined (numba_cache.py says why)
