"""Parameter layouts: the order of a record's flat float64 array, declared once by name.

The numba kernels read a parameter record (a frozen dataclass) as a float64 array, indexed by integer
module constants. Kept by hand beside the packing code, an index can drift from the packing order
unnoticed (it once did). A Layout is that order: each name's index, the offset of a nested record's
array and the size are generated from the names, and `pack` writes the array by the same names, so
the indices cannot disagree with the packing.

    SV = Layout.of(Servovalve)                  # the dataclass fields, in declaration order
    Q_N = SV["rated_flow"]                      # 0: a plain int (numba freezes it into the kernels)
    HLA = Layout("rho", "nu", ("servovalve", SV), "p_s")    # names, and nested layouts
    HLA["servovalve"], HLA["p_s"], HLA.n        # 2 (offset of the valve's array), 2 + SV.n, 3 + SV.n
    HLA.pack(dict(rho=..., nu=..., servovalve=valve, p_s=...))  # a mapping, or an object's attributes
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields, is_dataclass

import numpy as np


class Layout:
    """Entries in packing order: a name (one float64) or (name, Layout) (a nested record's array)."""

    def __init__(self, *entries):
        self._index: dict[str, int] = {}
        self.subs: dict[str, Layout] = {}          # the nested layouts by name
        n = 0
        for entry in entries:
            name, sub = (entry, None) if isinstance(entry, str) else entry
            if not isinstance(name, str) or name in self._index:
                raise ValueError(f"Layout: entry names must be distinct strings, got {name!r}")
            if sub is not None and not isinstance(sub, Layout):
                raise ValueError(f"Layout: entry {name!r} must nest a Layout, got {sub!r}")
            self._index[name] = n
            if sub is not None:
                self.subs[name] = sub
            n += 1 if sub is None else sub.n
        self.n = n                                 # size of the packed array
        self.names = tuple(self._index)

    @classmethod
    def of(cls, record_type: type) -> "Layout":
        """The fields of a dataclass, in declaration order, one float64 each."""
        if not (isinstance(record_type, type) and is_dataclass(record_type)):
            raise ValueError(f"Layout.of needs a dataclass, got {record_type!r}")
        return cls(*(f.name for f in fields(record_type)))

    def __getitem__(self, name: str) -> int:
        """The index of `name`; for a nested layout, the offset of its first entry."""
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(f"Layout has no entry {name!r}; it has {', '.join(self.names)}") from None

    def __repr__(self) -> str:
        return f"Layout({', '.join(self.names)}; n={self.n})"

    def pack(self, values) -> np.ndarray:
        """float64[n] from a mapping with exactly these names, or an object having each as an attribute.

        A nested entry takes a record (packed by its layout) or its float64[sub.n] array."""
        if isinstance(values, Mapping):
            get = values.__getitem__
            missing = [k for k in self.names if k not in values]
            extra = [k for k in values if k not in self._index]
        else:
            get = values.__getattribute__
            missing = [k for k in self.names if not hasattr(values, k)]
            extra = []
        if missing or extra:
            raise ValueError(f"Layout.pack: missing {missing}, unknown {extra} (layout {self.names})")
        out = np.empty(self.n, dtype=np.float64)
        for name, i in self._index.items():
            v = get(name)
            sub = self.subs.get(name)
            if sub is None:
                try:
                    out[i] = v
                except (TypeError, ValueError):
                    raise ValueError(f"Layout.pack: {name!r} must be a number, got {v!r}") from None
            else:
                a = v if isinstance(v, np.ndarray) else sub.pack(v)
                if a.shape != (sub.n,):
                    raise ValueError(f"Layout.pack: {name!r} needs {sub.n} values, got shape {a.shape}")
                out[i:i + sub.n] = a
        return out
