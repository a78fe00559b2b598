"""The rig's actuators as compiled models: the electro-hydraulic HLA (hydraulics/) and the brake EMAs (ema/)."""

from . import numba_cache as _numba_cache

_numba_cache.configure()            # before numba is imported (numba_cache.py says why)
