"""Parameter files, presets and ``--set`` overrides -> :class:`WellParams`.

A parameter file is TOML with one table per subsystem, named like the fields of
:class:`~rodpump.simulator.well.WellParams`::

    name = "my-well"
    [geometry]            # seed coordinates ...
    crank_radius_m = "43 in"
    [geometry.api]        # ... or API 11E dimensions instead (A, C, I, K, P, R)
    [[rods.tapers]]
    length_m = "2100 ft"
    diameter_m = "7/8 in"  # fractions are allowed for inches

Values are SI numbers or strings with a unit ("86 in", "7000 ft", "150 psi",
"6 SPM"); the unit is converted by :func:`rodpump.units.parse_quantity`, the one
place where field units are handled.  The expected dimension follows from the
parameter name's suffix (``_m``, ``_Pa``, ...).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import re
import tomllib
from importlib import resources
from pathlib import Path

from rodpump.errors import ParameterError
from rodpump.simulator.motor import MotorParams
from rodpump.simulator.pump import PumpParams
from rodpump.simulator.pumping_unit import UnitGeometry, UnitMasses
from rodpump.simulator.reservoir import ReservoirParams
from rodpump.simulator.rod_string import RodStringParams, RodTaper
from rodpump.simulator.supply import GridSupply
from rodpump.simulator.transmission import TransmissionParams
from rodpump.simulator.well import (
    FluidParams,
    SimulationSettings,
    WellboreParams,
    WellParams,
)
from rodpump.units import dimension_of, parse_quantity

SECTIONS = {
    "motor": MotorParams, "supply": GridSupply, "transmission": TransmissionParams,
    "geometry": UnitGeometry, "masses": UnitMasses, "rods": RodStringParams,
    "pump": PumpParams, "fluid": FluidParams, "wellbore": WellboreParams,
    "reservoir": ReservoirParams, "simulation": SimulationSettings,
}
_FRACTION = re.compile(r"^\s*(\d+)\s*-?\s*(\d+)/(\d+)\s*(in|inch)\s*$|^\s*(\d+)/(\d+)\s*(in|inch)\s*$")
_API_KEYS = ("A", "C", "I", "K", "P", "R")
_API_EXTRA = ("rotation", "unit_type")   # allowed beside the API dimensions
#: parameters that must be integers (TOML and --set may give them as floats or strings)
_INT_FIELDS = {("motor", "pole_pairs"), ("rods", "n_elements"),
               ("simulation", "max_cycles"), ("simulation", "min_cycles")}


#: parameters whose name suffix does not say their dimension (``_Nm`` reads as torque)
_DIMENSION_OVERRIDE = {"contact_stiffness_Nm": "N/m", "B_friction_Nms": "Nms"}
#: parameters whose value is a word, not a number
_STRING_FIELDS = {("reservoir", "ipr"), ("simulation", "level_mode"),
                  ("geometry", "rotation"), ("geometry", "unit_type")}  # +1/-1 or a name


def _dimension(section: str, key: str) -> str | None:
    if key in _DIMENSION_OVERRIDE:
        return _DIMENSION_OVERRIDE[key]
    if section.endswith("api") and key not in _API_EXTRA:
        return "m"
    return dimension_of(key)


def _convert(section: str, key: str, value, is_word: bool = False):
    """A parameter-file value -> SI number (strings with units converted), words kept.

    A unit on a dimensionless or integer parameter is refused ("40 in" is not a gear ratio).
    """
    name = f"{section}.{key}"
    if is_word or (section, key) in _STRING_FIELDS or not isinstance(value, str):
        return value
    m = _FRACTION.match(value)
    if m:
        if int(m.group(3) or m.group(6)) == 0:
            raise ParameterError(f"{name} = {value!r}: the fraction has a zero denominator")
        if m.group(1):
            inches = int(m.group(1)) + int(m.group(2)) / int(m.group(3))
        else:
            inches = int(m.group(5)) / int(m.group(6))
        value = f"{inches} in"
    dim = _dimension(section, key)
    if dim is None:
        # a dimensionless value has no unit to read, so a string is a typing error
        # (n_elements = "30"): refused, as the dataclasses refuse strings
        kind = "an integer" if (section, key) in _INT_FIELDS else "a number"
        if _PLAIN_NUMBER.match(value):
            raise ParameterError(f"{name} = {value!r} is a string; {name} is dimensionless: "
                                 f"give {kind} without quotes")
        raise ParameterError(f"{name} = {value!r}: {name} is dimensionless; give {kind} "
                             f"without quotes and without a unit")
    return parse_quantity(value, name, dim)


_PLAIN_NUMBER = re.compile(r"^\s*[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?\s*$")


def _with_range(e: ParameterError, cls, section: str, key: str, d: dict) -> ParameterError:
    """``e`` (a value of ``section.key`` that is no number) with the allowed range of the
    parameter, which its dataclass states when it refuses a NaN there (the other values of
    ``d`` as given); ``e`` itself when the range cannot be found so."""
    msg = str(e)
    if "is not a number or a '<number> <unit>' string" not in msg or "allowed range" in msg:
        return e
    kw = {}
    for k, v in d.items():
        try:
            kw[k] = _convert(section, k, v) if k != key else math.nan
        except ParameterError:
            continue
    try:
        cls(**kw)
    except (ParameterError, TypeError) as probe:
        m = re.match(rf"^{re.escape(f'{section}.{key}')} = nan\b.*?(in the allowed range .*)$",
                     str(probe))
        if m:
            return ParameterError(f"{msg} {m.group(1)}")
    return e


def _build(cls, section: str, d: dict):
    if not isinstance(d, dict):
        raise ParameterError(f"{section} must be a table of parameters, got {d!r}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    kw = {}
    for key, val in d.items():
        if key not in fields:
            raise ParameterError(
                f"{section}.{key} is not a known parameter (known: {', '.join(fields)})")
        ann = fields[key].type if isinstance(fields[key].type, str) else \
            getattr(fields[key].type, "__name__", "")
        try:
            kw[key] = _convert(section, key, val,
                               is_word=ann.replace(" ", "").startswith("str"))
        except ParameterError as e:
            raise _with_range(e, cls, section, key, d) from None
        if (section, key) in _INT_FIELDS:
            kw[key] = _as_int(f"{section}.{key}", kw[key])
    try:
        return cls(**kw)
    except TypeError as e:  # missing required argument
        missing = [n for n, f in fields.items()
                   if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
                   and n not in kw]
        raise ParameterError(
            f"{section} is missing required parameter(s): {', '.join(missing) or str(e)}") from None


def params_from_dict(d: dict) -> WellParams:
    """Build a validated :class:`WellParams` from a nested mapping (TOML layout)."""
    d = copy.deepcopy(d)
    kw = {}
    for key in list(d):
        if key in ("name", "description"):
            kw[key] = str(d.pop(key))
            if key == "name" and not kw[key].strip():
                raise ParameterError(f"name = {kw[key]!r} is blank: give the well a name of "
                                     f"at least one visible character (e.g. name = \"my-well\")")
        elif key == "source":
            d.pop(key)
        elif key not in SECTIONS:
            raise ParameterError(
                f"{key} is not a known section (known: name, description, {', '.join(SECTIONS)})")
    for sec, cls in SECTIONS.items():
        if sec not in d:
            continue
        body = d[sec]
        if sec == "geometry" and isinstance(body, dict) and "api" in body:
            api = body.pop("api")
            if not isinstance(api, dict):
                raise ParameterError(f"geometry.api must be a table of A, C, I, K, P, R, got {api!r}")
            if body and set(body) - set(_API_EXTRA):
                k = sorted(set(body) - set(_API_EXTRA))[0]
                raise ParameterError(
                    f"geometry.{k} = {body[k]!r}: this well gives its unit as a [geometry.api] "
                    "table (A, C, I, K, P, R); give either seed coordinates or API dimensions, "
                    "not both (change geometry.api.* instead)")
            bad = set(api) - set(_API_KEYS) - set(_API_EXTRA)
            if bad:
                raise ParameterError(f"geometry.api.{sorted(bad)[0]} is not an API 11E dimension "
                                     f"(known: {', '.join(_API_KEYS + _API_EXTRA)})")
            missing = [k for k in _API_KEYS if k not in api]
            if missing:
                raise ParameterError(f"geometry.api is missing {', '.join(missing)}")
            vals = {k: _convert("geometry.api", k, api[k]) for k in _API_KEYS}
            rot = api.get("rotation", body.get("rotation", -1))
            kind = api.get("unit_type", body.get("unit_type", "conventional"))
            kw[sec] = UnitGeometry.from_api(**vals, rotation=rot, unit_type=kind)
            continue
        if sec == "rods" and isinstance(body, dict):
            if "tapers" in body:
                tapers = body["tapers"]
                if not isinstance(tapers, list):
                    raise ParameterError("rods.tapers must be a list of tables")
                body["tapers"] = tuple(_build(RodTaper, f"rods.tapers[{i}]", t)
                                       for i, t in enumerate(tapers))
            if isinstance(body.get("break_depth_m"), str) and body["break_depth_m"].lower() == "none":
                body["break_depth_m"] = None
        kw[sec] = _build(cls, sec, body)
    return WellParams(**kw)


def _as_int(name, v):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ParameterError(f"{name} = {v!r} is not an integer")
    f = float(v)
    if not math.isfinite(f) or not f.is_integer():
        raise ParameterError(f"{name} = {v!r} is not an integer")
    return int(f)


# ---- presets --------------------------------------------------------------------------
def preset_names() -> list[str]:
    """Names of the built-in presets."""
    files = resources.files("rodpump") / "presets"
    return sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".toml"))


def preset_dict(name: str) -> dict:
    """The raw TOML mapping of a preset (a name from :func:`preset_names`, never a path)."""
    names = preset_names()
    if not isinstance(name, str) or name not in names:
        raise ParameterError(f"preset = {name!r} is not a built-in preset "
                             f"(known: {', '.join(names)}; give a file with --params instead)")
    f = resources.files("rodpump") / "presets" / f"{name}.toml"
    return tomllib.loads(f.read_text(encoding="utf-8"))


def load_preset(name: str = "seed-default") -> WellParams:
    """A built-in preset as :class:`WellParams` (see ``rodpump presets``)."""
    return params_from_dict(preset_dict(name))


#: deepest nesting of tables and arrays a parameter file may have (the deepest real one,
#: [[rods.tapers]] with a list value, has 4)
MAX_TOML_DEPTH = 16


def _depth(obj) -> int:
    """Nesting depth of dicts and lists (iterative: no recursion on hostile input)."""
    deepest, stack = 0, [(obj, 1)]
    while stack:
        o, d = stack.pop()
        if isinstance(o, dict):
            items = o.values()
        elif isinstance(o, list):
            items = o
        else:
            continue
        deepest = max(deepest, d)
        if deepest > MAX_TOML_DEPTH:
            return deepest
        stack.extend((x, d + 1) for x in items)
    return deepest


def parse_toml(text: str, what: str) -> dict:
    """``tomllib.loads`` with one-line errors naming ``what`` (a :class:`ParameterError`),
    also for input nested so deeply that the parser would recurse without end."""
    try:
        d = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(f"{what} is not valid TOML: {e}") from None
    except RecursionError:
        d = None
    if d is None or _depth(d) > MAX_TOML_DEPTH:
        raise ParameterError(f"{what} is nested too deeply for a parameter file (tables or "
                             f"arrays more than {MAX_TOML_DEPTH} levels deep)")
    return d


def read_params_file(path: str | Path) -> dict:
    """Read a TOML parameter file into a mapping (errors name the file).

    The file must be UTF-8 text (a UTF-8 byte-order mark is accepted) of at most 10 MB.
    """
    if not isinstance(path, (str, Path)) or str(path).strip() == "":
        raise ParameterError(f"--params = {str(path)!r} is empty: give the path of a TOML "
                             f"parameter file")
    p = Path(path)
    try:
        if not p.is_file():
            raise ParameterError(f"--params = {str(p)!r}: no such file"
                                 + (" (it is a folder)" if p.is_dir() else ""))
        size = p.stat().st_size
        if size > 10_000_000:
            raise ParameterError(f"--params = {str(p)!r} is {size / 1e6:.0f} MB; a parameter file "
                                 f"is at most 10 MB of TOML text")
        raw = p.read_bytes()
    except OSError as e:
        raise ParameterError(f"--params = {str(p)!r}: cannot read it "
                             f"({e.strerror or type(e).__name__})") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ParameterError(f"--params = {str(p)!r} is not UTF-8 text (byte {e.start}: "
                             f"{raw[e.start:e.start + 1]!r}); save it as UTF-8 TOML") from None
    if "\x00" in text:
        raise ParameterError(f"--params = {str(p)!r} is not a text file (it contains NUL bytes)")
    d = parse_toml(text, f"--params = {str(p)!r}")
    if not d:
        raise ParameterError(f"--params = {str(p)!r} is empty (no parameters); give at least "
                             f"one table such as [pump]")
    return d


def merge(base: dict, over: dict) -> dict:
    """Deep-merge ``over`` into a copy of ``base`` (lists are replaced)."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            if k == "geometry" and ("api" in v) != ("api" in out[k]):
                out[k] = copy.deepcopy(v)  # switching between coordinate systems
            else:
                out[k] = merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def apply_overrides(d: dict, assignments: list[str]) -> dict:
    """Apply ``key=value`` overrides with dotted keys (``rods.tapers.0.length_m=600``)."""
    out = copy.deepcopy(d)
    for a in assignments:
        if not isinstance(a, str) or "=" not in a:
            raise ParameterError(f"--set {a!r} must look like section.key=value")
        key, val = a.split("=", 1)
        parts = key.strip().split(".")
        if parts in (["name"], ["description"]):
            out[parts[0]] = val.strip()
            continue
        if len(parts) < 2 or any(not q.strip() for q in parts):
            raise ParameterError(f"--set {a!r}: the key must be section.parameter, e.g. "
                                 f"pump.plunger_diameter_m=0.05")
        if val.strip() == "":
            raise ParameterError(f"--set {a!r}: no value after '='")
        node = out
        for i, part in enumerate(parts[:-1]):
            if isinstance(node, list):
                node = _list_item(node, part, a)
                continue
            node = node.setdefault(part, {})
            if not isinstance(node, (dict, list)):
                raise ParameterError(f"--set {a!r}: {'.'.join(parts[:i + 1])} is not a table")
        if isinstance(node, list):
            raise ParameterError(f"--set {a!r}: {'.'.join(parts[:-1])} is a list of tables; "
                                 f"name a parameter of one element, e.g. "
                                 f"{'.'.join(parts[:-1])}.0.length_m")
        node[parts[-1]] = _literal(val.strip())
    return out


def _list_item(node: list, part: str, a: str):
    try:
        i = int(part)
    except ValueError:
        raise ParameterError(f"--set {a!r}: {part!r} is not a list index (0 ... "
                             f"{len(node) - 1})") from None
    if not 0 <= i < len(node):
        raise ParameterError(f"--set {a!r}: list index {i} is outside the allowed range "
                             f"[0, {len(node) - 1}]")
    return node[i]


def _literal(s: str):
    try:
        v = tomllib.loads(f"v = {s}")["v"]
    except tomllib.TOMLDecodeError:
        return s  # bare strings such as 86 in
    except RecursionError:
        v = None
    if v is None or _depth(v) > MAX_TOML_DEPTH:
        raise ParameterError(f"--set value {s[:40]!r}... is nested more than {MAX_TOML_DEPTH} "
                             f"levels deep")
    return v


def resolve_params(preset: str | None = None, params_file: str | None = None,
                   overrides: list[str] | None = None) -> WellParams:
    """Preset (default ``seed-default``) + parameter file + ``--set`` overrides.

    The parameter file is merged over the preset, so it needs to give only what differs
    (lists such as ``rods.tapers`` are replaced as a whole).
    """
    base = preset_dict("seed-default" if preset is None else preset)
    if params_file is not None:
        base = merge(base, read_params_file(params_file))
    if overrides:
        base = apply_overrides(base, overrides)
    return params_from_dict(base)


# ---- writing a parameter set back ------------------------------------------------------
def params_to_dict(p: WellParams) -> dict:
    """The TOML layout of a :class:`WellParams` (SI numbers, seed coordinates)."""
    out = {"name": p.name, "description": p.description}
    for sec in SECTIONS:
        obj = getattr(p, sec)
        d = {}
        for f in dataclasses.fields(obj):
            v = getattr(obj, f.name)
            if f.name.startswith("_") or v is None:
                continue
            if sec == "rods" and f.name == "tapers":
                d["tapers"] = [dataclasses.asdict(t) for t in v]
                continue
            d[f.name] = v
        out[sec] = d
    return out


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if v != v:
            raise ValueError("NaN cannot be written to a parameter file")
        if v in (float("inf"), float("-inf")):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        # a TOML basic string: JSON's escapes (\\ \" \n \r \t \b \f \uXXXX for the other
        # control characters) are TOML's; DEL must be escaped too
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, (list, tuple)) and all(isinstance(x, (int, float)) and not
                                            isinstance(x, bool) for x in v):
        return "[" + ", ".join(_toml_value(float(x)) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} to TOML")


def params_to_toml(p: WellParams) -> str:
    """A parameter file that :func:`resolve_params` reads back to the same parameters."""
    d = params_to_dict(p)
    lines = [f"name = {_toml_value(d.pop('name'))}",
             f"description = {_toml_value(d.pop('description'))}"]
    for sec, body in d.items():
        tapers = body.pop("tapers", None)
        lines += ["", f"[{sec}]"]
        lines += [f"{k} = {_toml_value(v)}" for k, v in body.items()]
        for t in tapers or []:
            lines += ["", f"[[{sec}.tapers]]"]
            lines += [f"{k} = {_toml_value(v)}" for k, v in t.items()]
    return "\n".join(lines) + "\n"
