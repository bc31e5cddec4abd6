"""The pytest bindings of the firmware: ctypes over build/libfwapp.so.

Each module here has its C half beside it (NAME_shim.c: a flat API over one
part of firmware/core or firmware/app). Every array crosses as a flat
float32 or int32 buffer, so the two halves must agree on each length: every
shim exports PREFIX_abi(name), the length it reads or writes under that
name, and each module checks its own lengths against it when it first loads
the library (check_abi). A mismatch raises AbiMismatch, never a silent
misread.
"""
from __future__ import annotations

import ctypes

import numpy as np

from biped_hil import paths

F32P = ctypes.POINTER(ctypes.c_float)
I32P = ctypes.POINTER(ctypes.c_int)
_LIBS: dict[bool, ctypes.CDLL] = {}
_CHECKED: set[tuple] = set()


class AbiMismatch(RuntimeError):
    """The Python and C halves of a binding disagree on an array's length."""


def lib(q16: bool = False) -> ctypes.CDLL:
    """build/libfwapp.so, or its Q16.16 build (make q16), loaded once."""
    if q16 not in _LIBS:
        path = paths.BUILD / ("q16" if q16 else "") / "libfwapp.so"
        if not path.is_file():
            raise FileNotFoundError(f"{path} is missing: run 'make{' q16' if q16 else ''}'")
        _LIBS[q16] = ctypes.CDLL(str(path))
    return _LIBS[q16]


def check_abi(L: ctypes.CDLL, prefix: str, lengths: dict[str, int]) -> ctypes.CDLL:
    """Raises AbiMismatch unless the shim's PREFIX_abi gives each length
    (checked once per library and shim); returns L."""
    key = (id(L), prefix, tuple(sorted(lengths.items())))
    if key in _CHECKED:
        return L
    abi = getattr(L, f"{prefix}_abi")
    abi.restype = ctypes.c_int
    abi.argtypes = [ctypes.c_char_p]
    wrong = {name: (n, abi(name.encode())) for name, n in lengths.items() if abi(name.encode()) != n}
    if wrong:
        detail = ", ".join(f"{name}: Python {py}, C {c}" + (" (unknown to C)" if c < 0 else "")
                           for name, (py, c) in wrong.items())
        raise AbiMismatch(f"{prefix}: the bindings disagree with their shim on {detail}")
    _CHECKED.add(key)
    return L


def floats(x, n: int | None = None) -> np.ndarray:
    """x as a contiguous flat float32 array; ValueError unless it has n values."""
    a = np.ascontiguousarray(np.asarray(x, dtype=np.float32).reshape(-1))
    if n is not None and a.size != n:
        raise ValueError(f"expected {n} values, got {a.size}")
    return a


def ints(x, n: int | None = None) -> np.ndarray:
    """x as a contiguous flat int32 array; ValueError unless it has n values."""
    a = np.ascontiguousarray(np.asarray(x, dtype=np.int32).reshape(-1))
    if n is not None and a.size != n:
        raise ValueError(f"expected {n} values, got {a.size}")
    return a


def ptr(a: np.ndarray):
    """The C pointer of a float32 or int32 array made by floats, ints or zeros."""
    return a.ctypes.data_as(I32P if a.dtype == np.int32 else F32P)


def zeros(n: int, dtype=np.float32) -> np.ndarray:
    return np.zeros(n, dtype=dtype)
