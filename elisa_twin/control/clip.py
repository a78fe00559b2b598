"""clip(x, lo, hi): the controllers' min(max(x, lo), hi), at a fifth of its cost.

The builtins min and max take any number of arguments (an argument tuple and an iterator per call):
~0.27 us each on the development host, so min(max(...)) ~0.54 us, against ~0.10 us for this function;
nine of them run in every controller tick. clip makes the builtins' comparisons in their order
(max(a, b) is b if b > a else a; min(a, b) is b if b < a else a), so it returns the same object in every
case: ties, signed zeros and NaN included.
"""

from __future__ import annotations


def clip(x, lo, hi):
    """min(max(x, lo), hi), exactly."""
    x = lo if lo > x else x
    return hi if hi < x else x
