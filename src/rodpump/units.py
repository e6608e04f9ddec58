"""Field units at the edges: the one place where non-SI values are converted.

Everything inside rodpump is SI.  Parameter files and the CLI may give a value
as a number (taken as SI) or as a string with a unit, e.g. ``"86 in"``,
``"7000 ft"``, ``"1.5 in"``, ``"7/8 in"``, ``"1 1/2 in"``, ``"6 SPM"``, ``"150 psi"``,
``"150 psig"``, ``"300 bbl/d"``, ``"300 BPD"``, ``"20000 lbs"``, ``"320000 in-lbs"``,
``"62.4 lb/ft3"``, ``"86 inches"``: :func:`parse_quantity` converts such a string to the SI
unit expected by the parameter (the spellings of field data sheets and well-analysis
exports are aliases of the table's units, case-insensitive where that is unambiguous).
Pressures inside rodpump are gauge pressures: ``psi`` and ``psig`` are the same, ``psia``
has the atmosphere taken off.

Outputs in field units go through :func:`to_field` and :func:`display`, whose
:data:`DISPLAY_UNITS` says which unit each kind of quantity is shown in for ``--units si``
and ``--units field`` (in for positions, ft for depths, lb for loads, kin-lb for torque,
psi, bbl/d, hp, ...).

pint is not used: the quantities here are a fixed table of oilfield spellings (psig, BPD,
in-lbs, kin-lb, "7/8 in") that pint does not know without custom definitions, gauge
pressure would need its offset units, and the table costs nothing at import time; the
test suite checks every factor against its definition.
"""

from __future__ import annotations

import math
import re

from rodpump.errors import ParameterError

#: factor to SI and the SI dimension of each accepted unit
_UNITS: dict[str, tuple[float, str]] = {
    # length
    "m": (1.0, "m"), "mm": (1e-3, "m"), "cm": (1e-2, "m"), "km": (1e3, "m"),
    "in": (0.0254, "m"), "inch": (0.0254, "m"), "ft": (0.3048, "m"),
    # area
    "m2": (1.0, "m2"), "mm2": (1e-6, "m2"), "cm2": (1e-4, "m2"), "in2": (0.0254**2, "m2"),
    # volume
    "m3": (1.0, "m3"), "l": (1e-3, "m3"), "bbl": (0.158987294928, "m3"),
    "in3": (0.0254**3, "m3"), "ft3": (0.3048**3, "m3"), "gal": (0.003785411784, "m3"),
    # mass
    "kg": (1.0, "kg"), "t": (1e3, "kg"), "lbm": (0.45359237, "kg"),
    # force
    "N": (1.0, "N"), "kN": (1e3, "N"), "lb": (4.4482216152605, "N"), "lbf": (4.4482216152605, "N"),
    "klb": (4448.2216152605, "N"), "daN": (10.0, "N"), "kgf": (9.80665, "N"),
    "tf": (9806.65, "N"),  # kilogram-force and tonne-force (metric dynamometers)
    # stiffness (spring rate) and rotational damping
    "N/m": (1.0, "N/m"), "kN/m": (1e3, "N/m"), "lb/in": (4.4482216152605 / 0.0254, "N/m"),
    "Nms": (1.0, "Nms"), "N*m*s": (1.0, "Nms"),
    # torque
    "Nm": (1.0, "Nm"), "kNm": (1e3, "Nm"), "in-lb": (0.1129848290276167, "Nm"),
    "ft-lb": (1.3558179483314004, "Nm"), "kin-lb": (112.9848290276167, "Nm"),
    # pressure
    "Pa": (1.0, "Pa"), "kPa": (1e3, "Pa"), "MPa": (1e6, "Pa"), "GPa": (1e9, "Pa"),
    "bar": (1e5, "Pa"), "atm": (101325.0, "Pa"), "psi": (6894.757293168, "Pa"),
    # density
    "kg/m3": (1.0, "kg/m3"), "g/cm3": (1e3, "kg/m3"),
    # viscosity
    "Pa*s": (1.0, "Pa*s"), "cP": (1e-3, "Pa*s"), "mPa*s": (1e-3, "Pa*s"),
    # rate
    "m3/s": (1.0, "m3/s"), "m3/d": (1.0 / 86400.0, "m3/s"), "bbl/d": (0.158987294928 / 86400.0, "m3/s"),
    # productivity index
    "m3/s/Pa": (1.0, "m3/s/Pa"), "m3/d/MPa": (1.0 / 86400.0 / 1e6, "m3/s/Pa"),
    "bbl/d/psi": (0.158987294928 / 86400.0 / 6894.757293168, "m3/s/Pa"),
    # speed / frequency
    "rad/s": (1.0, "rad/s"), "rpm": (2 * math.pi / 60.0, "rad/s"),
    "SPM": (1.0 / 60.0, "Hz"), "spm": (1.0 / 60.0, "Hz"), "Hz": (1.0, "Hz"),
    # time
    "s": (1.0, "s"), "ms": (1e-3, "s"), "min": (60.0, "s"), "h": (3600.0, "s"),
    # power / energy
    "W": (1.0, "W"), "kW": (1e3, "W"), "hp": (745.69987158227, "W"),
    "J": (1.0, "J"), "kJ": (1e3, "J"), "kWh": (3.6e6, "J"),
    # angle
    "rad": (1.0, "rad"), "deg": (math.pi / 180.0, "rad"),
    # inertia
    "kgm2": (1.0, "kgm2"), "kg*m2": (1.0, "kgm2"), "lb-ft2": (0.0421401100938048, "kgm2"),
    # electrical
    "V": (1.0, "V"), "kV": (1e3, "V"), "A": (1.0, "A"), "ohm": (1.0, "ohm"), "H": (1.0, "H"),
    "mH": (1e-3, "H"),
}

_UNITS.update({
    "lb/ft3": (0.45359237 / 0.3048**3, "kg/m3"), "lb/gal": (0.45359237 / 0.003785411784, "kg/m3"),
    "Mcf/d": (28.316846592 / 86400.0, "m3/s"), "psi/ft": (6894.757293168 / 0.3048, "Pa/m"),
    "Pa/m": (1.0, "Pa/m"), "kPa/m": (1e3, "Pa/m"), "ft/s": (0.3048, "m/s"), "m/s": (1.0, "m/s"),
    "lb/ft": (4.4482216152605 / 0.3048, "N/m"),
})

#: spellings of field data -> a unit of :data:`_UNITS` (looked up lower-case, spaces removed)
_ALIASES = {
    "inch": "in", "inches": "in", '"': "in", "in.": "in", "feet": "ft", "foot": "ft", "'": "ft",
    "ft.": "ft", "meter": "m", "meters": "m", "metre": "m", "metres": "m",
    "lbs": "lb", "lbf": "lb", "lbsf": "lb", "pounds": "lb", "pound": "lb", "klbs": "klb",
    "kips": "klb", "kip": "klb", "kn": "kN", "n": "N", "dan": "daN",
    "psig": "psi", "psi(g)": "psi", "kpa": "kPa", "mpa": "MPa", "pa": "Pa", "gpa": "GPa",
    "bbl/day": "bbl/d", "bpd": "bbl/d", "b/d": "bbl/d", "bbls/d": "bbl/d", "bbl/d": "bbl/d",
    "stb/d": "bbl/d", "bfpd": "bbl/d", "bopd": "bbl/d", "bwpd": "bbl/d", "m3/day": "m3/d",
    "m3/d": "m3/d", "mcf/d": "Mcf/d", "mcfd": "Mcf/d", "mscf/d": "Mcf/d",
    "in-lbs": "in-lb", "in-lb": "in-lb", "inlb": "in-lb", "in*lb": "in-lb", "in.lb": "in-lb",
    "in-lbf": "in-lb", "lb-in": "in-lb", "lbf-in": "in-lb", "lbs-in": "in-lb",
    "inch-pounds": "in-lb", "inch-lbs": "in-lb", "ft-lbs": "ft-lb", "lb-ft": "ft-lb",
    "ft-lbf": "ft-lb", "kin-lbs": "kin-lb", "kin-lb": "kin-lb", "min-lb": "kin-lb",
    "m-in-lb": "kin-lb", "m-in-lbs": "kin-lb", "min-lbs": "kin-lb", "kinlb": "kin-lb",
    "nm": "Nm", "n-m": "Nm", "n*m": "Nm", "knm": "kNm", "kn-m": "kNm",
    "lb/ft3": "lb/ft3", "lb/ft^3": "lb/ft3", "lbm/ft3": "lb/ft3", "pcf": "lb/ft3",
    "lb/cuft": "lb/ft3", "ppg": "lb/gal", "lb/gal": "lb/gal", "kg/m^3": "kg/m3",
    "spm": "SPM", "strokes/min": "SPM", "rpm": "rpm", "hz": "Hz",
    "cp": "cP", "cps": "cP", "hp": "hp", "kw": "kW", "w": "W", "kwh": "kWh",
    "degrees": "deg", "degree": "deg", "°": "deg", "sec": "s", "seconds": "s",
    "mm": "mm", "cm": "cm", "km": "km", "kg": "kg", "lbm": "lbm", "in2": "in2", "sq.in": "in2",
    "in^2": "in2", "ft3": "ft3", "cu.ft": "ft3", "bbl": "bbl", "bbls": "bbl",
    "psi/ft": "psi/ft", "ft/s": "ft/s", "ft/sec": "ft/s", "lb/ft": "lb/ft", "lbs/ft": "lb/ft",
}
#: gauge pressure offset of absolute units [Pa] (rodpump's pressures are gauge)
_ABSOLUTE = {"psia": (6894.757293168, 101325.0), "bara": (1e5, 101325.0)}

_QTY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\s\d].*?)?\s*$")
#: "7/8 in", "1 1/2 in", "1-1/2 in", '1 1/2"'
_FRACTION = re.compile(r"^\s*(?:(\d+)[\s\-]+)?(\d+)\s*/\s*(\d+)\s*(.*?)\s*$")


def _unit_key(unit: str) -> str | None:
    """The :data:`_UNITS` key of a unit as field data spell it, or None."""
    if unit in _UNITS:
        return unit
    k = re.sub(r"\s+", "", unit.strip()).lower()
    if k in _ALIASES:
        return _ALIASES[k]
    hits = [u for u in _UNITS if u.lower() == k]      # case-insensitive when unambiguous
    return hits[0] if len(hits) == 1 else None

#: common SI unit suffixes of parameter names -> dimension
SUFFIX_DIMENSION = {
    "_m": "m", "_m2": "m2", "_m3": "m3", "_kg": "kg", "_N": "N", "_Nm": "Nm", "_Pa": "Pa",
    "_kgm3": "kg/m3", "_Pas": "Pa*s", "_m3s": "m3/s", "_m3sPa": "m3/s/Pa", "_rad_s": "rad/s",
    "_Hz": "Hz", "_s": "s", "_W": "W", "_rad": "rad", "_kgm2": "kgm2", "_V": "V", "_ohm": "ohm",
    "_H": "H",
}


def dimension_of(name: str) -> str | None:
    """SI dimension implied by a parameter name's unit suffix (``"depth_m"`` -> ``"m"``)."""
    best = None
    for suf, dim in SUFFIX_DIMENSION.items():
        if name.endswith(suf) and (best is None or len(suf) > len(best[0])):
            best = (suf, dim)
    return None if best is None else best[1]


def parse_quantity(value, name: str = "value", dimension: str | None = None) -> float:
    """Convert a number or a ``"<number> <unit>"`` string to SI.

    Parameters
    ----------
    value : float or str
        A plain number (taken as already SI) or a string such as ``"86 in"``.
    name : str
        Parameter name, used in error messages.
    dimension : str, optional
        Expected SI dimension (e.g. ``"m"``); a unit of another dimension is an error.

    Returns
    -------
    float
        The value in SI units.
    """
    if isinstance(value, bool):
        raise ParameterError(f"{name} = {value!r} is not a number")
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        raise ParameterError(f"{name} = {value!r} is not a number or a '<number> <unit>' string")
    fr = _FRACTION.match(value)
    if fr:
        if int(fr.group(3)) == 0:
            raise ParameterError(f"{name} = {value!r}: the fraction has a zero denominator")
        num = int(fr.group(1) or 0) + int(fr.group(2)) / int(fr.group(3))
        unit = fr.group(4).strip()
    else:
        m = _QTY.match(value)
        if not m:
            raise ParameterError(f"{name} = {value!r} is not a number or a '<number> <unit>' "
                                 f"string")
        num = float(m.group(1))
        unit = (m.group(2) or "").strip()
    if not unit:
        if not math.isfinite(num):
            raise ParameterError(f"{name} = {value!r} is not a finite number")
        return num
    absu = unit.strip().lower()
    if absu in _ABSOLUTE:
        if dimension not in (None, "Pa"):
            raise ParameterError(f"{name} = {value!r}: unit '{unit}' is a Pa unit, expected a "
                                 f"{dimension} unit")
        f, p_atm = _ABSOLUTE[absu]
        return num * f - p_atm
    key = _unit_key(unit)
    if key is None:
        known = ", ".join(sorted(u for u, (_, d) in _UNITS.items() if dimension in (None, d)))
        comma = re.match(r",\d", unit)        # '1,75 in': a decimal comma
        raise ParameterError(f"{name} = {value!r}: unknown unit '{unit}' (known: {known}; "
                             f"field spellings such as psig, BPD, lbs, in-lbs, inches too)"
                             + ("; write the decimal with a point, e.g. "
                                f"{value.replace(',', '.', 1)!r}" if comma else ""))
    factor, dim = _UNITS[key]
    if dimension is not None and dim != dimension:
        raise ParameterError(
            f"{name} = {value!r}: unit '{unit}' is a {dim} unit, expected a {dimension} unit")
    v = num * factor
    if not math.isfinite(v):
        raise ParameterError(f"{name} = {value!r} is not a finite number in SI ({v})")
    return v


def to_field(value_si: float, unit: str) -> float:
    """Convert an SI value to a field unit (e.g. ``to_field(x, "in")``)."""
    if unit not in _UNITS:
        raise ParameterError(f"unit = {unit!r} is not a known unit")
    return value_si / _UNITS[unit][0]


#: the unit each kind of quantity is shown in, per unit system (``--units si|field``)
DISPLAY_UNITS: dict[str, dict[str, str]] = {
    "si": {"position": "m", "length": "m", "depth": "m", "load": "kN", "torque": "kNm",
           "pressure": "MPa", "stress": "MPa", "rate": "m3/d", "volume": "m3", "power": "kW",
           "energy": "kJ", "density": "kg/m3", "speed": "m/s", "diameter": "mm",
           "gas_rate": "m3/d", "mass": "kg", "viscosity": "Pa*s", "motor_torque": "Nm",
           "angular_speed": "rad/s"},
    "field": {"position": "in", "length": "ft", "depth": "ft", "load": "lb", "torque": "kin-lb",
              "pressure": "psi", "stress": "psi", "rate": "bbl/d", "volume": "bbl",
              "power": "hp", "energy": "kWh", "density": "lb/ft3", "speed": "ft/s",
              "diameter": "in", "gas_rate": "Mcf/d", "mass": "lbm", "viscosity": "cP",
              "motor_torque": "ft-lb", "angular_speed": "rpm"},
}


def check_units(system: str) -> str:
    """``system`` if it is ``"si"`` or ``"field"`` (the ``--units`` choices), else an error."""
    if system not in DISPLAY_UNITS:
        raise ParameterError(f"--units = {system!r} must be one of {', '.join(DISPLAY_UNITS)}")
    return system


def display_unit(kind: str, system: str = "si") -> str:
    """The unit a ``kind`` of quantity (``"load"``, ``"position"``, ...) is shown in."""
    return DISPLAY_UNITS[check_units(system)][kind]


def display(value_si, kind: str, system: str = "si"):
    """An SI value (number or array) in the display unit of ``kind`` for ``system``."""
    u = display_unit(kind, system)
    f = _UNITS[u][0]
    try:
        return value_si / f
    except TypeError:
        import numpy as np

        return np.asarray(value_si, dtype=float) / f


#: column-name suffix (SI) -> (field unit label for the new column name, key of _UNITS
#: whose factor converts it: m3/d -> bbl/d is the m3 -> bbl factor, m/s2 -> ft/s2 the m -> ft)
_COLUMN_SUFFIX = (
    ("_m3_s", "bbl_d", "bbl/d"), ("_m3_d", "bbl_d", "bbl"), ("_m_s2", "ft_s2", "ft"),
    ("_m_s", "ft_s", "ft/s"), ("_m3", "bbl", "bbl"), ("_Nm", "in_lb", "in-lb"),
    ("_N", "lb", "lb"), ("_Pa", "psi", "psi"), ("_W", "hp", "hp"), ("_J", "kWh", "kWh"),
    ("_kgm3", "lb_ft3", "lb/ft3"), ("_rad", "deg", "deg"), ("_m", None, None),
)
#: words of a length column shown in inches (positions, strokes, diameters); other
#: lengths (depths, levels, submergence) in feet
_INCH_WORDS = ("position", "stroke", "diameter", "radius", "travel", "stretch", "torque_factor")


def field_column(name: str) -> tuple[str, float] | None:
    """Field-unit name and divisor of an SI column (``"polished_rod_load_N"`` ->
    ``("polished_rod_load_lb", 4.448...)``), or None when the name has no SI suffix."""
    for suf, label, key in _COLUMN_SUFFIX:
        if name.endswith(suf):
            stem = name[: -len(suf)]
            if suf == "_m":
                inch = any(w in name for w in _INCH_WORDS)
                label, key = ("in", "in") if inch else ("ft", "ft")
            return f"{stem}_{label}", _UNITS[key][0]
    return None


def kind_column(name: str, kind: str, system: str = "field") -> tuple[str, float]:
    """Name and divisor of an SI column shown as a :data:`DISPLAY_UNITS` ``kind``: the SI
    unit suffix (``_Nm``, ``_rad_s``, ...) replaced by the display unit
    (``kind_column("torque_Nm", "motor_torque")`` -> ``("torque_ft_lb", 1.3558...)``)."""
    unit = display_unit(kind, system)
    stem = name
    for suf in sorted(SUFFIX_DIMENSION, key=len, reverse=True):
        if name.endswith(suf):
            stem = name[: -len(suf)]
            break
    label = re.sub(r"[^0-9A-Za-z]+", "_", unit).strip("_")
    return f"{stem}_{label}", _UNITS[unit][0]


def columns_in(data: dict, system: str = "si", kinds: dict | None = None) -> dict:
    """The columns of ``data`` in ``system``: unchanged for ``"si"``, renamed and converted
    for ``"field"`` (:func:`field_column`; columns without an SI suffix kept as they are).
    ``kinds`` names the :data:`DISPLAY_UNITS` kind of columns whose suffix alone does not
    say it (a motor torque ``torque_Nm`` in ft-lb, a speed ``speed_rad_s`` in rpm)."""
    if check_units(system) == "si":
        return dict(data)
    import numpy as np

    kinds = kinds or {}
    out = {}
    for k, v in data.items():
        fc = kind_column(k, kinds[k], system) if k in kinds else field_column(k)
        if fc is None:
            out[k] = v
        else:
            out[fc[0]] = np.asarray(v, dtype=float) / fc[1]
    return out


def table_in(keys, rows, system: str = "si", fields: dict | None = None,
             fmt: str = ".4g") -> tuple[list[str], list[list[str]]]:
    """The header and the rows, as text, of a table of SI values in ``system``.

    ``keys``: the columns; ``rows``: mappings column -> value; ``fields``: for ``"field"``,
    SI column -> (field column name, factor), the field value being the SI value times the
    factor (from :func:`to_field`, e.g. ``to_field(1.0, "bbl")`` for m3/d -> bbl/d); other
    columns and ``"si"`` unchanged.  A cell is ``""`` for None, the text of a value that is
    not a float, else the float in ``fmt``.
    """
    conv = (fields or {}) if check_units(system) == "field" else {}

    def cell(k, v):
        if v is None:
            return ""
        if not isinstance(v, float):
            return str(v)
        return f"{v * conv[k][1]:{fmt}}" if k in conv else f"{v:{fmt}}"

    return ([conv[k][0] if k in conv else k for k in keys],
            [[cell(k, r[k]) for k in keys] for r in rows])


#: SI unit of a number in a message -> the kind of quantity it is shown as
_TEXT_KINDS = {"N": "load", "kN": "load", "Nm": "torque", "kNm": "torque", "m": "depth",
               "Pa": "pressure", "kPa": "pressure", "MPa": "pressure"}
_TEXT_QTY = re.compile(r"(?<![\w.])([-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?) (kNm|Nm|kN|N|MPa|kPa|Pa|m)"
                       r"(?![\w/])")


def text_in(text: str, system: str = "si") -> str:
    """A message with SI quantities (``"... 10605 N ..."``, ``"... 1066.8 m"``) rewritten in
    the display units of ``system`` (loads lb, torques kin-lb, lengths ft, pressures psi for
    ``"field"``); unchanged for ``"si"``.  For messages written in SI by library code."""
    if check_units(system) == "si":
        return text

    def conv(m):
        v = float(m.group(1)) * _UNITS[m.group(2)][0]
        kind = _TEXT_KINDS[m.group(2)]
        d = display(v, kind, system)
        txt = f"{d:.0f}" if abs(d) >= 1000 else f"{d:.4g}"
        return f"{txt} {display_unit(kind, system)}"

    return _TEXT_QTY.sub(conv, text)
