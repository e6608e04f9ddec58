"""Unit spellings of field files -> :mod:`rodpump.units` names and SI factors.

Every conversion goes through :func:`rodpump.units.parse_quantity` (the one place field units
are converted); this module only knows how files spell them (``"lbs"``, ``"KN"``, ``"kgf"``,
``"x1000 lb"``, Cyrillic and Chinese spellings) and which units a quantity may have.
"""

from __future__ import annotations

import re

from rodpump.errors import ParameterError
from rodpump.units import parse_quantity

#: unit spellings seen in field files -> rodpump.units names ("frac" / "%": of the stroke)
_UNIT_ALIASES = {
    "m": "m", "meter": "m", "meters": "m", "metre": "m", "metres": "m", "mm": "mm", "cm": "cm",
    "in": "in", "inch": "in", "inches": "in", '"': "in", "ins": "in",
    "ft": "ft", "feet": "ft", "foot": "ft", "'": "ft",
    "n": "N", "newton": "N", "newtons": "N", "kn": "kN", "dan": "daN",
    "lb": "lb", "lbs": "lb", "lbf": "lb", "pound": "lb", "pounds": "lb", "#": "lb",
    "klb": "klb", "klbs": "klb", "kip": "klb", "kips": "klb", "klbf": "klb", "mlbs": "klb",
    "kgf": "kgf", "kg": "kgf", "kp": "kgf", "tf": "tf", "t": "tf", "tonf": "tf", "ton": "tf",
    "tonnes": "tf", "tonne": "tf",
    "s": "s", "sec": "s", "secs": "s", "second": "s", "seconds": "s", "ms": "ms", "msec": "ms",
    "min": "min", "h": "h",
    "w": "W", "kw": "kW", "hp": "hp", "watt": "W", "watts": "W",
    "rad": "rad", "deg": "deg", "degree": "deg", "degrees": "deg", "°": "deg",
    "%": "%", "pct": "%", "percent": "%", "%_stroke": "%", "%_of_stroke": "%",
    "frac": "frac", "fraction": "frac", "norm": "frac", "normalized": "frac",
    "normalised": "frac", "pu": "frac", "p.u.": "frac", "-": "frac",
    "hz": "Hz", "khz": "kHz",
    # Cyrillic and Chinese spellings
    "м": "m", "мм": "mm", "см": "cm", "дюйм": "in", "н": "N", "кн": "kN", "дан": "daN",
    "кгс": "kgf", "тс": "tf", "т": "tf", "с": "s", "сек": "s", "мс": "ms", "мин": "min",
    "вт": "W", "квт": "kW", "лс": "hp", "米": "m", "毫米": "mm", "厘米": "cm", "牛": "N",
    "千牛": "kN", "吨": "tf", "秒": "s", "毫秒": "ms", "分": "min", "瓦": "W",
    "千瓦": "kW", "度": "deg",
}


_DIM = {"position": "m", "load": "N", "time": "s", "power": "W", "angle": "rad"}


def canonical_unit(unit: str | None) -> str | None:
    """A unit as written in a file -> its :mod:`rodpump.units` name.

    Parameters
    ----------
    unit : str or None  As written: ``"lbs"``, ``"KN"``, ``"inches"``, ``"Вт"``, ``"千瓦"``.

    Returns
    -------
    str or None
        ``"lb"``, ``"kN"``, ``"in"``, ``"W"``, ``"kW"``; ``"%"`` / ``"frac"`` for a position
        as a percent / fraction of the stroke; an unknown spelling stripped (the conversion
        then names it); None for None.
    """
    if unit is None:
        return None
    u = unit.strip().strip(".")
    low = re.sub(r"\s+", "_", u.lower())
    if low in _UNIT_ALIASES:
        return _UNIT_ALIASES[low]
    if u.lower().rstrip(".") in _UNIT_ALIASES:
        return _UNIT_ALIASES[u.lower().rstrip(".")]
    return u


_MULT = re.compile(r"^(?:x\s*)?(\d+(?:\.\d*)?(?:[eE]\d+)?)\s*\*?\s*([^\d\s].*)$|"
                   r"^([^\d\s].*?)\s*[x*]\s*(\d+(?:\.\d*)?(?:[eE]\d+)?)$")


def _factor(unit: str, dim: str, what: str) -> float:
    """SI factor of ``unit`` for dimension ``dim`` (through :func:`parse_quantity`); a
    multiplier is allowed: ``1000 lb``, ``x1000 lbs``, ``lbs x 1000``, ``10^3 lb``."""
    m = _MULT.match(str(unit).strip().replace("10^3", "1000").replace("10³", "1000"))
    if m:
        k, rest = (m.group(1), m.group(2)) if m.group(1) else (m.group(4), m.group(3))
        return float(k) * _factor(rest, dim, what)
    u = canonical_unit(unit)
    if u in ("%", "frac"):
        raise ParameterError(f"{what}: unit '{unit}' is a fraction, expected a {dim} unit")
    try:
        return parse_quantity(f"1 {u}", what, dim)
    except ParameterError as e:
        if "unknown unit" in str(e):
            hint = ("; kVA/VA is apparent power, the diagnosis needs active power (W)"
                    if str(u).lower().endswith("va") else "")
            raise ParameterError(f"{what}: unknown unit '{unit}' (known: "
                                 f"{', '.join(_KNOWN[dim])}{hint})") from None
        m = re.search(r"is a (\S+) unit", str(e))
        raise ParameterError(f"{what}: unit '{unit}' is a {m.group(1) if m else 'different'} "
                             f"unit, expected a {dim} unit") from None


_KNOWN = {"m": ("m", "cm", "mm", "in", "ft", "% or fraction of the stroke"),
          "N": ("N", "kN", "daN", "lb", "klb", "kgf", "tf"),
          "s": ("s", "ms", "min", "h"), "W": ("W", "kW", "hp"), "rad": ("rad", "deg"),
          "Hz": ("Hz",)}


_UNIT_CANON = {"m", "cm", "mm", "in", "ft", "N", "kN", "daN", "lb", "klb", "kgf", "tf", "s",
               "ms", "min", "h", "W", "kW", "hp", "rad", "deg", "%", "frac", "Hz"}


def _is_unit_token(c) -> bool:
    """A cell of a units row: ``in``, ``[lb]``, ``(kW)``, ``lbs``, or empty."""
    t = str(c).strip().strip('"')
    if not t:
        return True
    t = t.strip("[]()").strip()
    return canonical_unit(t) in _UNIT_CANON and t not in ("-", "1")


def _dim_of(unit: str) -> str | None:
    """SI dimension of a unit as written (``"lbs"`` -> ``"N"``), None if unknown or a
    fraction."""
    u = canonical_unit(unit)
    if u in ("%", "frac"):
        return None
    for d in ("m", "N", "W", "s"):
        try:
            parse_quantity(f"1 {u}", "unit", d)
            return d
        except ParameterError:
            continue
    return None
