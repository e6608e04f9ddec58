"""Property-based fuzz test (hypothesis) over every parameter: values in and around their
ranges, units, types, parameter files and CLI strings.  Every case ends with a result whose
numbers are finite and physical, or with one line naming the parameter (ParameterError,
exit 2) or saying why the simulation cannot run (SimulationError, exit 3) - never another
exception, a traceback, NaN or a silent clamp.

Budget: the default profile keeps the suite quick (well under a minute of CPU: few
examples, small rod discretisations, one or two cycles).  ``RODPUMP_FUZZ=ci`` (set by
``.ci/run``) selects the longer profile; ``RODPUMP_FUZZ=long`` a much longer one.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from rodpump.config import (
    SECTIONS,
    apply_overrides,
    load_preset,
    params_from_dict,
    params_to_dict,
    preset_dict,
    preset_names,
)
from rodpump.errors import ParameterError, SimulationError

PROFILE = os.environ.get("RODPUMP_FUZZ", "default")
_COMMON = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None)
#: per-test settings (not a global profile, so other hypothesis tests keep theirs)
FUZZ = {"default": settings(max_examples=12, derandomize=True, **_COMMON),
        "ci": settings(max_examples=50, derandomize=True, **_COMMON),
        "long": settings(max_examples=1000, **_COMMON)}.get(PROFILE) \
    or settings(max_examples=12, derandomize=True, **_COMMON)
#: simulations per profile are bounded by the example counts above and this work cap
MAX_SECONDS_PER_RUN = {"default": 1.0, "ci": 2.0, "long": 10.0}.get(PROFILE, 1.0)


def _one_line(e: Exception) -> str:
    msg = str(e)
    assert msg and "\n" not in msg, repr(msg)
    assert "Traceback" not in msg
    return msg


# ---- every scalar parameter of every section, with its preset value --------------------------
def _scalar_keys():
    out = []
    for name in preset_names():
        d = params_to_dict(params_from_dict(preset_dict(name)))
        for sec in SECTIONS:
            for k, v in d[sec].items():
                if k == "tapers":
                    for i, t in enumerate(v):
                        for tk, tv in t.items():
                            out.append((name, f"{sec}.tapers.{i}.{tk}", tv))
                elif isinstance(v, (int, float)) and not isinstance(v, bool):
                    out.append((name, f"{sec}.{k}", v))
    return out


KEYS = _scalar_keys()
UNITS = ["m", "in", "ft", "kg", "N", "Pa", "psi", "s", "Hz", "SPM", "V", "W", "hp", "km", "cm",
         "bbl/d", "deg", "rad/s", "kN/m", "furlong", ""]


@st.composite
def value_for(draw, base):
    """A value near, around or far from a parameter's preset value, or of a wrong kind."""
    kind = draw(st.sampled_from(["scale", "scale", "scale", "special", "unit", "wrong_type"]))
    base = float(base)
    if kind == "scale":
        f = draw(st.floats(-3, 3)) if base != 0 else 0.0
        v = (base if base != 0 else draw(st.sampled_from([1e-9, 1e-3, 1.0, 1e3]))) * 10.0**f
        return repr(v if draw(st.booleans()) else -v)
    if kind == "special":
        return draw(st.sampled_from(["0", "-0.0", "nan", "inf", "-inf", "1e308", "5e-324",
                                     str(int(base) + 1) if base == int(base) else "1",
                                     "true"]))
    if kind == "unit":
        mag = draw(st.floats(1e-3, 1e4, allow_nan=False))
        return f'"{mag:.6g} {draw(st.sampled_from(UNITS))}"'.replace('  ', ' ')
    return draw(st.sampled_from(['"abc"', "[1, 2]", "{a = 1}", '""', '"12 in in"', '"1/0 in"',
                                 '"7/8 in"', '"1e999 m"']))


def _check_summary(r):
    s = r.summary
    for k, v in s.to_dict().items():
        if isinstance(v, float) and k != "clf":
            assert math.isfinite(v), (k, v)
    assert (s.energy_per_m3_J is None) == (not s.producing)
    assert 0.0 <= s.fillage <= 1.0
    assert s.stroke_m > 0 and s.spm > 0
    assert 0.0 <= s.submergence_m <= r.params.wellbore.pump_depth_m
    for name in r.timeseries.names:
        assert np.all(np.isfinite(r.timeseries[name])), name
    # the output samples are samples of the integration steps the summary was made from
    F = r.last_cycle["polished_rod_load_N"]
    assert F.max() <= s.pprl_N + 1e-6 and F.min() >= s.mprl_N - 1e-6
    assert s.stroke_m == pytest.approx(r.params.geometry.stroke_m, rel=2e-3)


def _run(p, cycles):
    from rodpump.simulator.simulation import estimate_work, simulate

    n = max(len(p.rods.tapers), min(p.rods.n_elements, 8))
    try:
        est = estimate_work(p, cycles=cycles, n_elements=n)
    except ParameterError as e:
        _one_line(e)
        return "refused"
    if est.seconds_per_cycle * cycles > MAX_SECONDS_PER_RUN:
        return "too long for this profile"  # the estimate itself was the answer
    try:
        r = simulate(p, cycles=cycles, n_elements=n)
    except (ParameterError, SimulationError) as e:
        _one_line(e)
        return type(e).__name__
    _check_summary(r)
    return "ok"


@FUZZ
@given(data=st.data())
def test_any_parameter_value_runs_or_is_refused_in_one_line(data):
    preset, key, base = data.draw(st.sampled_from(KEYS), label="parameter")
    sets = [f"{key}={data.draw(value_for(base), label='value')}"]
    if data.draw(st.booleans(), label="second parameter"):
        _, key2, base2 = data.draw(st.sampled_from([k for k in KEYS if k[0] == preset]))
        sets.append(f"{key2}={data.draw(value_for(base2))}")
    try:
        p = params_from_dict(apply_overrides(preset_dict(preset), sets))
    except ParameterError as e:
        msg = _one_line(e)
        assert " = " in msg or "--set" in msg, msg  # names what was wrong
        return
    _run(p, cycles=1)


@FUZZ
@given(sets=st.lists(st.text(max_size=40), max_size=3))
def test_any_set_string_is_parsed_or_refused_in_one_line(sets):
    try:
        params_from_dict(apply_overrides(preset_dict("seed-default"), sets))
    except ParameterError as e:
        _one_line(e)


@FUZZ
@given(raw=st.one_of(st.binary(max_size=300),
                     st.text(max_size=300).map(lambda s: s.encode("utf-8")),
                     st.text(max_size=100).map(lambda s: s.encode("utf-16")),
                     st.sampled_from([b"[pump]\nplunger_diameter_m = \"2 in\"\n",
                                      b"[rods]\nn_elements = 1e9\n", b"pump = 3\n",
                                      b"[[rods.tapers]]\nlength_m = 1\n",
                                      b"[geometry.api]\nA = 1\n", b"[geometry]\napi = 5\n"])))
def test_any_parameter_file_is_read_or_refused_in_one_line(tmp_path_factory, raw):
    from rodpump.config import resolve_params

    f = tmp_path_factory.mktemp("fuzz") / "w.toml"
    f.write_bytes(raw)
    try:
        resolve_params(params_file=str(f))
    except ParameterError as e:
        _one_line(e)


CLASSES = [cls for cls in SECTIONS.values()]
ODD = [None, True, "0.05", "2 in", b"1", [1.0], {"a": 1}, 1j, float("nan"), float("inf"),
       -1e300, object()]


@FUZZ
@given(cls=st.sampled_from(CLASSES), data=st.data())
def test_dataclass_constructors_refuse_wrong_types_with_the_name(cls, data):
    from rodpump.config import load_preset

    p = load_preset("seed-default")
    sec = [k for k, v in SECTIONS.items() if v is cls][0]
    obj = getattr(p, sec)
    fields = [f.name for f in dataclasses.fields(obj) if not f.name.startswith("_")]
    name = data.draw(st.sampled_from(fields))
    bad = data.draw(st.sampled_from(ODD))
    try:
        dataclasses.replace(obj, **{name: bad})
    except ParameterError as e:
        _one_line(e)
        return
    # accepted only where the value is a legitimate one for this field
    legit = {("R_fe_ohm", "inf")} | {(f.name, "None") for f in dataclasses.fields(obj)
                                      if "None" in str(f.type)}
    assert (name, repr(bad)) in legit, (sec, name, bad)


@FUZZ
@given(argv=st.lists(st.sampled_from(
    ["--out", "", "x", "--preset", "../seed-default", "seed-default", "--params", "/", "--set",
     "pump.plunger_diameter_m=0.05", "rods.n_elements=0", "--points", "0", "7", "-1",
     "--units", "field", "nope", "--cycles", "abc"]), max_size=6))
def test_cli_strings_give_exit_0_or_2_and_one_line(tmp_path_factory, argv):
    """unit-table (no simulation, so cheap) with random option strings."""
    import contextlib
    import io

    from rodpump.cli import main

    d = tmp_path_factory.mktemp("cli")
    argv = [a if a != "x" else str(d / "t.csv") for a in argv]
    buf_err, buf_out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(buf_err), contextlib.redirect_stdout(buf_out):
        try:
            rc = main(["unit-table", *argv])
        except SystemExit as e:  # argparse
            rc = e.code
    err = buf_err.getvalue().strip()
    assert rc in (0, 2), (argv, rc, err)
    if rc:
        assert len(err.splitlines()) == 1 and "Traceback" not in err, err


def _spelled(base, v):
    """``v`` to 6 digits, written as a float where the parameter is a float (167819.0, not
    167819: the same value; an integer spelling typed the compiled kernel anew, tens of
    seconds, and test_any_parameter_value_runs_or_is_refused_in_one_line draws integer
    spellings), as the 6 digits where it is an integer (a count: 13, or 25.9 refused)."""
    s = f"{v:.6g}"
    return repr(float(s)) if isinstance(base, float) else s


@pytest.mark.slow
@settings(FUZZ, max_examples={"default": 25, "ci": 30, "long": 400}.get(PROFILE, 25))
@given(data=st.data())
def test_random_wells_in_range_run_or_fail_clearly(data):
    """Several parameters at once, each inside (or near) its range: the combinations the
    cross-checks have to catch."""
    preset = data.draw(st.sampled_from(preset_names()))
    keys = [k for k in KEYS if k[0] == preset]
    chosen = data.draw(st.lists(st.sampled_from(keys), min_size=2, max_size=6,
                                unique_by=lambda k: k[1]))
    sets = [f"{k}={_spelled(b, float(b) * 10.0 ** data.draw(st.floats(-1, 1)))}"
            for _, k, b in chosen if not isinstance(b, bool)]
    assume(sets)
    try:
        p = params_from_dict(apply_overrides(preset_dict(preset), sets))
    except ParameterError as e:
        _one_line(e)
        return
    _run(p, cycles=2)


@FUZZ
@given(n=st.integers(16, 400), amps=st.lists(st.floats(-2e4, 2e4), min_size=1, max_size=4),
       peak=st.floats(-2e5, 0.0), stroke=st.floats(0.05, 8.0))
def test_surface_card_without_tension_is_refused_never_analysed(n, amps, peak, stroke):
    """A polished-rod load that is nowhere a tension (sign flipped, a pump card, a wrong
    column) is refused in one line; no pump card, fillage or torque is computed from it."""
    from rodpump.analysis import analyze_card
    from rodpump.config import load_preset

    th = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    x = 0.5 * stroke * (1.0 - np.cos(th))
    F = sum(a * np.sin((k + 1) * th) for k, a in enumerate(amps))
    F = F - F.max() + peak                     # the highest load is `peak` <= 0
    assume(np.ptp(F) > 1.0)
    with pytest.raises(ParameterError) as e:
        analyze_card(x, F, load_preset("seed-default"), "gibbs", period_s=10.0,
                     torque=False)
    assert "load" in _one_line(e.value)


@FUZZ
@given(blank=st.text(alphabet=" ,\t", max_size=6),
       cmd=st.sampled_from([["dataset", "generate", "--n", "1", "--states"],
                            ["energy", "advise", "--levers"],
                            ["simulate", "--state"]]))
def test_a_list_option_of_blanks_and_commas_is_refused(tmp_path_factory, blank, cmd):
    """'--states ,' or '--levers " "' names nothing: exit 2 naming the option, never a run
    over every state / lever or the normal well."""
    import contextlib
    import io

    from rodpump.cli import main

    d = tmp_path_factory.mktemp("blank")
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main([*cmd, blank, "--out", str(d / "o")])
    lines = err.getvalue().strip().splitlines()
    assert rc == 2 and len(lines) == 1 and f"{cmd[-1]} = " in lines[0], (cmd, blank, lines)
    assert not (d / "o").exists()


# ---- newer inputs: sample_well's liquid rate, speed-profile and fleet alarms options ----------
#: parameters whose documented range includes inf (no saturation, no iron loss)
INF_ALLOWED = {"motor.saturation_flux_Vs", "motor.R_fe_ohm"}


def _finite_numbers(d, path=""):
    """Every number of a nested parameter dict, with its dotted name, is finite (or an inf
    that the parameter documents)."""
    if isinstance(d, dict):
        for k, v in d.items():
            _finite_numbers(v, f"{path}.{k}" if path else str(k))
    elif isinstance(d, (list, tuple)):
        for i, v in enumerate(d):
            _finite_numbers(v, f"{path}.{i}")
    elif isinstance(d, (int, float)) and not isinstance(d, bool):
        assert math.isfinite(d) or (d == math.inf and path in INF_ALLOWED), (path, d)


@FUZZ
@given(q=st.one_of(st.floats(1.0, 400.0), st.floats(allow_nan=True, allow_infinity=True),
                   st.integers(-10, 10**4), st.floats(1.0, 400.0).map(np.float64)),
       seed=st.integers(0, 30), index=st.integers(0, 300))
def test_sample_well_liquid_rate_gives_a_finite_well_or_is_refused(q, seed, index):
    """``sample_well(..., liquid_rate_m3d=q)``: inside PRODUCTION_RANGE_M3D a well whose
    every parameter is finite; outside it (NaN, inf, <= 0, too high) one line naming the
    parameter, the value and the range."""
    from rodpump.states.population import PRODUCTION_RANGE_M3D, sample_well

    lo, hi = PRODUCTION_RANGE_M3D
    try:
        p = sample_well(seed, index, liquid_rate_m3d=q)
    except ParameterError as e:
        event("refused")
        msg = _one_line(e)
        assert not lo <= q <= hi, msg
        assert msg.startswith(f"liquid_rate_m3d = {q!r} ") and f"[{lo:g}, {hi:g}]" in msg, msg
        return
    assert lo <= q <= hi
    assert p.name == f"pop-{seed}-{index}"
    _finite_numbers(params_to_dict(p))
    assert p.pump.plunger_diameter_m > 0 and p.wellbore.pump_depth_m > 0


def _assert_refused_as_not_a_real_number(q):
    from rodpump.states.population import PRODUCTION_RANGE_M3D, sample_well

    lo, hi = PRODUCTION_RANGE_M3D
    with pytest.raises(ParameterError) as e:
        sample_well(9, 3, liquid_rate_m3d=q)
    msg = _one_line(e.value)
    assert msg == (f"liquid_rate_m3d = {q!r} is not a real number in the allowed range "
                   f"[{lo:g}, {hi:g}] m^3/d"), msg


@pytest.mark.parametrize("q", ["50", "50 m3/d", b"50", [50.0], (50.0,), {"q": 50.0}, 1j,
                               50 + 0j, True, False, np.True_])
def test_sample_well_liquid_rate_of_a_wrong_kind_is_refused_in_one_line(q):
    """A string, list, complex number or bool is refused as not a real number (not a
    TypeError from comparing it with the range), in one line with the allowed range."""
    _assert_refused_as_not_a_real_number(q)


@FUZZ
@given(q=st.one_of(st.text(max_size=8), st.lists(st.floats(1.0, 400.0), max_size=3),
                   st.complex_numbers(max_magnitude=400.0), st.booleans()))
def test_sample_well_liquid_rate_of_any_wrong_kind_is_refused_in_one_line(q):
    _assert_refused_as_not_a_real_number(q)


@FUZZ
@given(v=st.sampled_from([math.nan, math.inf, -math.inf, np.float64("nan"), np.float32("inf")]),
       lo=st.one_of(st.none(), st.floats(-1e6, 0.0)), span=st.floats(0.0, 1e6),
       hi_none=st.booleans(), lo_open=st.booleans(), hi_open=st.booleans(),
       unit=st.sampled_from(["", "m", "m^3/d"]))
def test_check_range_names_the_allowed_range_for_nan_and_inf(v, lo, span, hi_none, lo_open,
                                                             hi_open, unit):
    """NaN and +-inf are refused in one line naming the parameter, the value and the same
    range text as a finite value outside it."""
    from rodpump.errors import check_range

    hi = None if hi_none else (0.0 if lo is None else lo) + span
    kw = dict(unit=unit, lo_open=lo_open, hi_open=hi_open)
    with pytest.raises(ParameterError) as e:
        check_range("x.y", v, lo, hi, **kw)
    msg = _one_line(e.value)
    u = f" {unit}" if unit else ""
    head = f"x.y = {float(v)}{u} is not a finite number in the allowed range "
    assert msg.startswith(head), msg
    rng = msg[len(head):]
    far = -2e6 if lo is not None else 2e6  # outside whichever bound is there
    if lo is None and hi is None:
        return
    if lo is None:
        far = hi + 1.0
    with pytest.raises(ParameterError) as e2:
        check_range("x.y", far, lo, hi, **kw)
    assert _one_line(e2.value).endswith(f"is outside the allowed range {rng}"), (msg, e2.value)


def _cli_run(argv):
    import contextlib
    import io

    from rodpump.cli import main

    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            rc = main(argv)
        except SystemExit as e:  # argparse
            rc = e.code
    return rc, err.getvalue().strip(), out.getvalue()


#: option -> (good values, bad values) of `energy speed-profile`
SPEED_PROFILE_OPTIONS = {
    "--shape": (["sine", "square", "bottom", "reversals"], ["Sine", "", "cosine", "-1"]),
    "--direction": (["1", "-1", "+1"], ["0", "2", "x", "1.0", ""]),
    "--variations": (["0.2", "0.1,0.3", "0.5"], ["0", "nan", "0.5,0.6", "0.1,,0.2", "-0.1"]),
}


@st.composite
def speed_profile_argv(draw):
    """Options of `energy speed-profile`, each left out, good or bad (good more often)."""
    groups, bad = [], []
    for opt, (good, wrong) in SPEED_PROFILE_OPTIONS.items():
        kind = draw(st.sampled_from(["out", "good", "good", "bad"]))
        if kind != "out":
            v = draw(st.sampled_from(good if kind == "good" else wrong))
            groups.append([opt, v] if not v.startswith("-") else [f"{opt}={v}"])
            bad += [opt] if kind == "bad" else []
    flag = draw(st.sampled_from(["", "--rebalance", "--rebalance", "--rebalance=1"]))
    groups += [[flag]] if flag else []
    bad += ["--rebalance"] if "=" in flag else []
    return [a for g in draw(st.permutations(groups)) for a in g], bad


@FUZZ
@given(case=speed_profile_argv())
def test_speed_profile_shape_direction_rebalance_reach_the_study_or_exit_2(tmp_path_factory,
                                                                           case):
    """``energy speed-profile --shape/--direction/--rebalance`` (and --variations): a bad
    value is exit 2 with one line naming the option; good ones reach the study as given.
    The study itself (tens of seconds) is replaced by a spy: this checks the command line."""
    import rodpump.energy.speed as speed

    argv, bad = case
    seen = {}

    def spy(p, ks, **kw):
        seen.update(kw, ks=list(ks))
        raise SimulationError("spy: the study was reached")

    out = tmp_path_factory.mktemp("sp") / "o"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(speed, "speed_profile_study", spy)
        rc, err, _ = _cli_run(["energy", "speed-profile", "--quiet", "--out", str(out), *argv])
    lines = err.splitlines()
    assert len(lines) == 1 and "Traceback" not in err, (argv, rc, err)
    event(f"exit {rc}")
    if not bad:
        assert rc == 3 and "spy" in err, (argv, rc, err)

        def given_(opt, default):
            vals = [a.split("=", 1)[1] if "=" in a else argv[i + 1]
                    for i, a in enumerate(argv) if a.split("=", 1)[0] == opt]
            return vals[-1] if vals else default

        assert seen["shape"] == given_("--shape", "sine"), (argv, seen)
        assert type(seen["direction"]) is int, (argv, seen)
        assert seen["direction"] == int(given_("--direction", "1")), (argv, seen)
        assert seen["rebalance"] is ("--rebalance" in argv), (argv, seen)
        assert seen["ks"] == [float(x) for x in given_("--variations", "0.1,0.2,0.3").split(",")]
        return
    assert rc == 2 and not seen, (argv, rc, err)
    assert any(f"{opt}" in lines[0] for opt in bad), (argv, lines)


@FUZZ
@given(direction=st.one_of(st.sampled_from([1, -1, np.int64(1), np.int32(-1)]), st.one_of(
           st.sampled_from([True, False, np.True_, 1.0, -1.0, None, 1j, "1"]),
           st.integers(-3, 3), st.floats(-2.0, 2.0))),
       ks=st.one_of(st.lists(st.floats(0.0, 0.5, exclude_min=True), min_size=1, max_size=3),
                    st.lists(st.one_of(st.floats(-0.2, 0.7), st.sampled_from(
                        [0, 0.0, -0.0, 0.5, math.nan, math.inf, "0.2", True, None])),
                        max_size=3)))
def test_speed_profile_study_refuses_what_the_command_line_refuses(direction, ks):
    """``speed_profile_study(direction=..., variations=...)``: the rule of ``--direction``
    (the integer +1 or -1) and ``--variations`` (at least one, each in (0, 0.5]); a refused
    value in one line naming it and the allowed values, before any simulation."""
    import rodpump.simulator.simulation as simulation
    from rodpump.energy.speed import speed_profile_study

    d_ok = (isinstance(direction, (int, np.integer)) and not isinstance(direction, bool)
            and direction in (1, -1))
    k_ok = bool(ks) and all(isinstance(k, float) and 0.0 < k <= 0.5 for k in ks)

    def spy(*a, **kw):
        raise SimulationError("spy: the study was reached")

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(simulation, "simulate", spy)
        with pytest.raises((ParameterError, SimulationError)) as e:
            speed_profile_study(load_preset("seed-default"), ks, direction=direction)
    msg = _one_line(e.value)
    event("reached" if d_ok and k_ok else "refused")
    if d_ok and k_ok:
        assert isinstance(e.value, SimulationError) and "spy" in msg, msg
        return
    assert isinstance(e.value, ParameterError), msg
    if not d_ok:
        assert msg == (f"direction = {direction!r} is not one of the allowed values +1, -1 "
                       "(an integer)"), msg
    else:
        assert msg.startswith("variations") and "(0, 0.5]" in msg, msg


@pytest.fixture(scope="module")
def empty_fleet_store(tmp_path_factory):
    pytest.importorskip("sqlalchemy")
    pytest.importorskip("alembic")
    from rodpump.fleet.store import open_store

    path = tmp_path_factory.mktemp("fleet") / "fleet.sqlite"
    with open_store(str(path)):
        pass
    return str(path)


@FUZZ
@given(k=st.one_of(st.none(), st.integers(-3, 1005), st.sampled_from(["x", "2.5", "1e3", ""])),
       m=st.one_of(st.none(), st.integers(-3, 1005), st.sampled_from(["x", "2.5", "nan"])))
def test_fleet_alarms_persist_k_m_run_or_exit_2_naming_the_option(empty_fleet_store, k, m):
    """``fleet alarms --persist-k K --persist-m M``: 1 <= K <= M <= 1000 evaluates (an empty
    store: no alarms); anything else is exit 2, one line naming the option and its value."""
    argv = ["fleet", "--db", empty_fleet_store, "alarms"]
    argv += [] if k is None else ["--persist-k", str(k)]
    argv += [] if m is None else ["--persist-m", str(m)]
    rc, err, out = _cli_run(argv)
    event(f"exit {rc}")
    kk, mm = 2 if k is None else k, 3 if m is None else m
    if isinstance(kk, int) and isinstance(mm, int) and 1 <= mm <= 1000 and 1 <= kk <= mm:
        assert rc == 0 and out.startswith("0 alarms"), (argv, rc, err)
        return
    lines = err.splitlines()
    assert rc == 2 and len(lines) == 1 and "Traceback" not in err, (argv, rc, err)
    if not isinstance(kk, int):         # argparse reads --persist-k first
        assert f"--persist-k = '{kk}' is not an integer in the allowed range [1, 1000]" \
            in lines[0], lines
    elif not 1 <= kk <= 1000:
        assert f"--persist-k = {kk} " in lines[0] and "[1, 1000]" in lines[0], lines
    elif not isinstance(mm, int):
        assert f"--persist-m = '{mm}' is not an integer in the allowed range [1, 1000]" \
            in lines[0], lines
    elif not 1 <= mm <= 1000:
        assert f"--persist-m = {mm} " in lines[0] and "[1, 1000]" in lines[0], lines
    else:
        assert f"--persist-k = {kk} " in lines[0] and f"[1, {mm}]" in lines[0], lines


# ---- labelled field cards: `diagnose train --field-cards`, `diagnose evaluate --field-cards` --
#: the states of the tiny field cards, each its own card shape (a model can tell them apart)
FIELD_STATES = ("normal", "fluid_pound", "gas_interference")
#: what a card line / file of the generated field cards is, good more often
CARD_KINDS = ["good"] * 6 + ["wrong_columns", "non_number", "nan", "inf", "huge", "constant",
                             "too_short", "open", "unknown_label", "empty_label"]


def _tiny_card(state, j):
    """A closed card of 24 samples [m, kN] of ``state``'s shape (``j``: a little noise)."""
    k = FIELD_STATES.index(state)
    t = np.linspace(0.0, 1.0, 24, endpoint=False)
    x = 1.5 * (1.0 - np.cos(2 * np.pi * t))
    F = 50 + (10 + 4 * k) * np.tanh((1.5 + k) * np.sin(2 * np.pi * t + 0.4 * k)) \
        + 0.2 * np.sin(6 * np.pi * t + j)
    return x, F


def _card_cells(state, j, kind):
    """(positions, loads, label) text of one card of ``kind`` (CARD_KINDS)."""
    x, F = _tiny_card(state, j)
    xs, Fs = [f"{v:.3f}" for v in x], [f"{v:.2f}" for v in F]
    label = {"unknown_label": "bogus_state", "empty_label": ""}.get(kind, state)
    if kind == "wrong_columns":
        Fs = Fs[:-3]
    elif kind == "non_number":
        Fs[5] = "12,5kN" if j % 2 else "abc"
    elif kind in ("nan", "inf", "huge"):
        Fs[7] = {"nan": "nan", "inf": "-inf" if j % 2 else "inf", "huge": "1e308"}[kind]
    elif kind == "constant":
        Fs = ["50"] * len(Fs)
    elif kind == "too_short":
        xs, Fs = xs[:2], Fs[:2]
    elif kind == "open":
        xs, Fs = xs[:len(xs) // 2], Fs[:len(Fs) // 2]
    return xs, Fs, label


@st.composite
def field_card_inputs(draw):
    """A labelled field-card input: an sktime .ts text or a folder of card CSV files with a
    labels CSV, valid or malformed (wrong column counts, non-numbers, NaN/inf, unknown or
    empty labels, empty files, one state, too few cards), and the command to run on it."""
    fmt = draw(st.sampled_from(["ts", "ts", "folder"]))
    # valid inputs, valid ones with a bad card or two, and anything (edge cases)
    mode = draw(st.sampled_from(["valid", "valid", "mixed", "edge"]))
    n_states = draw(st.sampled_from([2, 3] if mode != "edge" else [1, 2, 2, 3]))
    states = list(draw(st.permutations(FIELD_STATES)))[:n_states]
    cards = []
    for s in states:
        for j in range(draw(st.integers(*{"valid": (3, 4), "mixed": (2, 4)}.get(mode, (0, 4))))):
            cards.append((s, j, "good" if mode != "edge" else draw(st.sampled_from(CARD_KINDS))))
    if mode == "mixed" and cards:
        for _ in range(draw(st.integers(1, 2))):
            i = draw(st.integers(0, len(cards) - 1))
            cards[i] = cards[i][:2] + (draw(st.sampled_from(CARD_KINDS[6:])),)
    special = None if mode == "valid" else draw(st.sampled_from(
        [None] * 6 + ["empty", "header_only", "binary", "no_labels", "labels_columns",
                      "labels_binary", "missing_file", "directory_card"]))
    cmd = draw(st.sampled_from(["train", "cv", "cv", "evaluate"]))
    k = draw(st.sampled_from([2, 2, 3, 4]))
    return fmt, cards, special, cmd, k


def _write_field_cards(root, fmt, cards, special):
    """The input of :func:`field_card_inputs` under ``root``: ``(--field-cards, --labels)``."""
    if fmt == "ts":
        path = root / "cards.ts"
        lines = ["# tiny labelled cards", "@problemName tiny", "@data"]
        for s, j, kind in cards:
            xs, Fs, label = _card_cells(s, j, kind)
            lines.append(f"{','.join(xs)}:{','.join(Fs)}:{label}")
        text = {"empty": "", "header_only": "\n".join(lines[:3]) + "\n"}.get(
            special, "\n".join(lines) + "\n")
        if special == "binary":
            path.write_bytes(b"\xff\xfe\x00\x01@data\n\x00\x00")
        else:
            path.write_text(text)
        return str(path), None
    folder = root / "cards"
    folder.mkdir()
    rows = ["file,state"]
    for i, (s, j, kind) in enumerate(cards):
        xs, Fs, label = _card_cells(s, j, kind)
        name = f"c{i}.csv"
        if special == "directory_card" and i == 0:
            (folder / name).mkdir()
        elif not (special == "missing_file" and i == 0):
            (folder / name).write_text("position_m,load_N\n" + "\n".join(
                f"{a},{b}" for a, b in zip(xs, Fs[:len(xs)], strict=False)) + "\n")
        rows.append(f"{name},{label}")
    labels = folder / "labels.csv"
    if special == "labels_columns":
        labels.write_text("name;label\n" + "\n".join(r.replace(",", ";") for r in rows[1:]))
    elif special == "labels_binary":
        labels.write_bytes(b"\xff\xfe\x00file,state\x00\n")
    elif special in ("empty", "header_only"):
        labels.write_text("" if special == "empty" else "file,state\n")
    elif special != "no_labels":
        labels.write_text("\n".join(rows) + "\n")
    return str(folder), None


def _finite_metrics(res):
    for key in ("accuracy", "macro_recall", "coverage"):
        assert math.isfinite(res[key]) and 0.0 <= res[key] <= 1.0, (key, res[key])


@settings(FUZZ, max_examples={"default": 8, "ci": 20, "long": 300}.get(PROFILE, 8))
@given(case=field_card_inputs())
def test_labelled_field_cards_train_and_evaluate_or_exit_2_in_one_line(tmp_path_factory, case):
    """``diagnose train --source card --field-cards PATH``, ``diagnose evaluate
    --field-cards PATH [--cv K]`` on generated field cards (tiny: 24 samples, a dozen cards,
    so one command takes a second or two): exit 0 with a finite result, or exit 2 with one
    error line naming the problem (the cards left out are logged above it, one line each);
    never a traceback or an internal error."""
    import json

    fmt, cards, special, cmd, k = case
    root = tmp_path_factory.mktemp("fc")
    path, labels = _write_field_cards(root, fmt, cards, special)
    lab = [] if labels is None else ["--labels", labels]
    out = root / "out"
    if cmd == "train":
        argv = ["diagnose", "train", "--source", "card", "--field-cards", path, *lab,
                "--out", str(root / "m.json.gz")]
    else:
        argv = ["diagnose", "evaluate", "--field-cards", path, *lab, "--out", str(out)]
        argv += ["--cv", str(k)] if cmd == "cv" else ["--model", "builtin:card"]
    rc, err, stdout = _cli_run(argv)
    lines = err.splitlines()
    event(f"{cmd} exit {rc}")
    assert "Traceback" not in err and "internal error" not in err, (argv, err)
    assert rc in (0, 2), (argv, rc, err)
    errors = [ln for ln in lines if ": error: " in ln]
    if rc == 2:
        assert len(errors) == 1 and lines[-1] == errors[0], (argv, err)
        assert any(o in errors[0] for o in ("--field-cards", "--labels", "--cv", "--states")), \
            (argv, errors)
        return
    assert not errors, (argv, err)
    if cmd == "train":
        m = re.search(r"CV balanced accuracy by well (\S+),", stdout)
        assert m and math.isfinite(float(m.group(1))), stdout
        assert (root / "m.json.gz").is_file()
    else:
        _finite_metrics(json.loads((out / "metrics.json").read_text()))


def _ts_of(path, cards):
    lines = ["@problemName tiny", "@data"]
    for s, j, kind in cards:
        xs, Fs, label = _card_cells(s, j, kind)
        lines.append(f"{','.join(xs)}:{','.join(Fs)}:{label}")
    path.write_text("\n".join(lines) + "\n")
    return str(path)


@pytest.mark.parametrize("per_state, argv, line", [
    # found by the property test above (each was an internal error or named no option)
    ({"normal": 3}, ["train", "--source", "card"],
     "--field-cards = '{p}': the cards are all of one state (normal, 3 cards); a model needs "
     "cards of 2 states or more (add cards of another state, or train beside a simulated "
     "set: --data)"),
    ({"normal": 2, "fluid_pound": 2}, ["train", "--source", "card"], None),
    ({"normal": 2, "fluid_pound": 2, "gas_interference": 2}, ["evaluate", "--cv", "2"], None),
    ({"normal": 3, "fluid_pound": 2}, ["evaluate", "--cv", "2"],
     "--cv = 2: too few field cards a state for 2-fold cross-validation: fold 1 trains on"),
])
def test_few_field_cards_train_or_are_refused_naming_the_option(per_state, argv, line,
                                                                tmp_path):
    p = _ts_of(tmp_path / "c.ts", [(s, j, "good") for s, n in per_state.items()
                                   for j in range(n)])
    out = ["--out", str(tmp_path / ("m.json.gz" if argv[0] == "train" else "ev"))]
    rc, err, _ = _cli_run(["diagnose", *argv, "--field-cards", p, *out])
    assert "internal error" not in err and "Traceback" not in err, err
    if line is None:
        assert rc == 0, err
        return
    assert rc == 2 and err.splitlines()[-1].startswith("rodpump: error: "), err
    assert line.format(p=p) in err.splitlines()[-1], err


def test_unreadable_labels_and_ts_files_are_one_line_naming_the_option(tmp_path):
    good = [(s, j, "good") for s in FIELD_STATES for j in range(3)]
    _write_field_cards(tmp_path, "folder", good, None)
    d = tmp_path / "cards"
    (d / "bin.csv").write_bytes(b"\xff\xfe\x00file,state\x00\n")
    cases = [
        (["--field-cards", str(d), "--labels", str(d / "bin.csv")],
         f"--labels = '{d / 'bin.csv'}' is not a text CSV of columns file,state ("),
        (["--field-cards", str(d), "--labels", str(d)],
         f"--labels = '{d}' is a folder; give the CSV file with columns file,state"),
    ]
    ts = tmp_path / "bin.ts"
    ts.write_bytes(b"\xff\xfe@data\n")
    cases.append((["--field-cards", str(ts)],
                  f"--field-cards = '{ts}': cannot be read as a .ts text file ("))
    bad = _ts_of(tmp_path / "u.ts", good[:3] + [("normal", 9, "unknown_label")])
    cases.append((["--field-cards", bad], "label 'bogus_state' is not a state of `rodpump "
                                          "states` (one of double_valve_leak, "))
    for args, line in cases:
        rc, err, _ = _cli_run(["diagnose", "evaluate", "--cv", "2", *args, "--out",
                               str(tmp_path / "ev")])
        assert rc == 2 and len(err.splitlines()) == 1 and line in err, (args, err)
        assert "--states" not in err, err


def test_a_folder_that_is_no_generated_set_is_named_by_its_option(tmp_path):
    """``--data`` (it said ``DIR = ...``, the name of `dataset info`'s argument)."""
    for cmd in (["train", "--out", str(tmp_path / "m.json.gz")],
                ["evaluate", "--out", str(tmp_path / "ev")]):
        rc, err, _ = _cli_run(["diagnose", *cmd, "--data", str(tmp_path)])
        assert rc == 2 and err == (f"rodpump: error: --data = '{tmp_path}' is not a "
                                   "generated set (no manifest.json)"), err
