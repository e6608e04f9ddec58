"""Error types and parameter-validation helpers shared by all of rodpump.

Every invalid input raises :class:`ParameterError` whose message names the
parameter, its value and the allowed range, in one line.  The CLI prints that
line (no traceback) and exits with status 2.
"""

from __future__ import annotations

import math
import numbers

import numpy as np


class ParameterError(ValueError):
    """A parameter is outside its allowed range or inconsistent with others."""


class SimulationError(RuntimeError):
    """The simulation could not produce a valid result (e.g. it diverged)."""


class WorkWarning(UserWarning):
    """A run is estimated to take long (the message gives the estimate)."""


def as_number(name: str, value, unit: str = "") -> float:
    """``value`` as a float, or a :class:`ParameterError` naming ``name``.

    Only real numbers are accepted (Python or NumPy ints and floats).  Strings are refused
    even when they look like numbers: units are read at the edges (parameter files, ``--set``,
    :func:`rodpump.units.parse_quantity`), never inside the dataclasses, so that ``"0.05"``
    cannot silently mean metres when the user meant inches.  Booleans and ``None`` are
    refused as well.
    """
    u = f" [{unit}]" if unit else ""
    if isinstance(value, (str, bytes)):
        raise ParameterError(
            f"{name} = {value!r} is a string; give a number{u} (SI) - strings with units such "
            f"as '2.25 in' are read by parameter files and --set, or use "
            f"rodpump.units.parse_quantity")
    if value is None or isinstance(value, (bool, np.bool_)) or isinstance(value, complex) \
            or not isinstance(value, (numbers.Real, np.integer, np.floating)):
        raise ParameterError(f"{name} = {value!r} is not a number{u}")
    return float(value)


def check_int(name: str, value, lo: int, hi: int) -> int:
    """Validate an integer parameter in [lo, hi] (a float with an integral value is accepted)."""
    if isinstance(value, (str, bytes)) or value is None or isinstance(value, (bool, np.bool_)) \
            or not isinstance(value, (numbers.Real, np.integer, np.floating)):
        raise ParameterError(f"{name} = {value!r} is not an integer in the allowed range "
                             f"[{lo}, {hi}]")
    f = float(value)
    if not math.isfinite(f) or not f.is_integer() or not lo <= f <= hi:
        raise ParameterError(f"{name} = {value!r} is not an integer in the allowed range "
                             f"[{lo}, {hi}]")
    return int(f)


def check_range(name: str, value, lo=None, hi=None, *, unit: str = "",
                lo_open: bool = False, hi_open: bool = False) -> float:
    """Validate that ``value`` is a finite number inside [lo, hi].

    Parameters
    ----------
    name : str
        Parameter name used in the error message (e.g. ``"rods.taper[0].length_m"``).
    value : float
        The value to check.
    lo, hi : float or None
        Bounds; ``None`` means unbounded on that side.
    unit : str
        Unit shown in the message, e.g. ``"m"``.
    lo_open, hi_open : bool
        Whether the bound itself is excluded.

    Returns
    -------
    float
        ``value`` converted to float.
    """
    u = f" {unit}" if unit else ""
    v = as_number(name, value, unit)
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    rng = f"{'(' if lo_open or lo is None else '['}{lo_s}, {hi_s}{')' if hi_open or hi is None else ']'}"
    if not math.isfinite(v):
        raise ParameterError(f"{name} = {v}{u} is not a finite number in the allowed range "
                             f"{rng}{u}")
    bad = False
    if lo is not None and (v < lo or (lo_open and v == lo)):
        bad = True
    if hi is not None and (v > hi or (hi_open and v == hi)):
        bad = True
    if bad:
        raise ParameterError(f"{name} = {v:g}{u} is outside the allowed range {rng}{u}")
    return v
