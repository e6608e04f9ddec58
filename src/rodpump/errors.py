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


def allowed_range(lo=None, hi=None, *, unit: str = "", lo_open: bool = False,
                  hi_open: bool = False) -> str:
    """The allowed range as every message writes it: ``[1, 10000]``, ``(0, 86400] s``,
    ``[1, inf)``; ``None`` is an open, infinite side."""
    def b(x, inf):
        return inf if x is None else (str(x) if isinstance(x, (int, np.integer))
                                      and not isinstance(x, bool) else f"{x:g}")
    rng = (f"{'(' if lo_open or lo is None else '['}{b(lo, '-inf')}, {b(hi, 'inf')}"
           f"{')' if hi_open or hi is None else ']'}")
    return rng + (f" {unit}" if unit else "")


def not_in_range(name: str, value, kind: str, allowed: str) -> ParameterError:
    """The one-line error of a value that is not ``kind`` (``"an integer"``, ``"a number"``)
    inside ``allowed`` (:func:`allowed_range`): ``--cycles = 'abc' is not an integer in the
    allowed range [1, 10000]``."""
    return ParameterError(f"{name} = {value!r} is not {kind} in the allowed range {allowed}")


def as_number(name: str, value, unit: str = "", allowed: str = "") -> float:
    """``value`` as a float, or a :class:`ParameterError` naming ``name`` (and the
    ``allowed`` range, :func:`allowed_range`, when given).

    Only real numbers are accepted (Python or NumPy ints and floats).  Strings are refused
    even when they look like numbers: units are read at the edges (parameter files, ``--set``,
    :func:`rodpump.units.parse_quantity`), never inside the dataclasses, so that ``"0.05"``
    cannot silently mean metres when the user meant inches.  Booleans and ``None`` are
    refused as well.
    """
    u = f" [{unit}]" if unit else ""
    where = f" in the allowed range {allowed}" if allowed else u
    if isinstance(value, (str, bytes)):
        raise ParameterError(
            f"{name} = {value!r} is a string; give a number{where} (SI) - strings with units "
            f"such as '2.25 in' are read by parameter files and --set, or use "
            f"rodpump.units.parse_quantity")
    if value is None or isinstance(value, (bool, np.bool_)) or isinstance(value, complex) \
            or not isinstance(value, (numbers.Real, np.integer, np.floating)):
        if allowed:
            raise not_in_range(name, value, "a number", allowed)
        raise ParameterError(f"{name} = {value!r} is not a number{u}")
    return float(value)


def check_int(name: str, value, lo: int | None, hi: int | None) -> int:
    """Validate an integer parameter in [lo, hi] (a float with an integral value is accepted;
    ``None``: unbounded on that side)."""
    rng = allowed_range(lo, hi)
    bad = not_in_range(name, value, "an integer", rng)
    if isinstance(value, (str, bytes)) or value is None or isinstance(value, (bool, np.bool_)) \
            or not isinstance(value, (numbers.Real, np.integer, np.floating)):
        raise bad
    if isinstance(value, (int, np.integer)):
        v = int(value)
    else:
        f = float(value)
        if not math.isfinite(f) or not f.is_integer():
            raise bad
        v = int(f)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ParameterError(f"{name} = {v} is outside the allowed range {rng}")
    return v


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
    rng = allowed_range(lo, hi, lo_open=lo_open, hi_open=hi_open)
    v = as_number(name, value, unit, allowed=rng + u)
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
