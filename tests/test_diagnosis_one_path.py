"""The one diagnosis path: the same file answered alike by the CLI, the Python API and the
REST app; records of any length; plausibility ranges; the model registry by name;
fillage / fluid load against the state."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rodpump
from rodpump.errors import ParameterError

ROOT = Path(__file__).resolve().parents[1]


def _cli(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    return subprocess.run([sys.executable, "-m", "rodpump.cli", "diagnose", *map(str, args)],
                          capture_output=True, text=True, env=env)


@pytest.fixture(scope="module")
def runs():
    """seed-default normal and with a fluid pound, run to periodic steady state (severity
    0.3: the built-in power model answers it clearly, fluid pound 0.66 against hitting top
    0.23; at 0.5 the two are a close call, 0.51 / 0.46)."""
    from rodpump.states import apply_states

    p = rodpump.load_preset("seed-default")
    out = {}
    for name, spec in (("normal", None), ("fluid_pound", "fluid_pound:0.3")):
        pp = p if spec is None else apply_states(p, spec)
        out[name] = rodpump.simulate(pp).last_cycle
    return out


def _write(path, header, *cols):
    np.savetxt(path, np.column_stack(cols), delimiter=",", header=header, comments="",
               fmt="%.9g")
    return path


@pytest.fixture(scope="module")
def files(runs, tmp_path_factory):
    d = tmp_path_factory.mktemp("onepath")
    c = runs["fluid_pound"]
    t = np.asarray(c["t_s"]) - c["t_s"][0]
    return {
        "power": _write(d / "power.csv", "t_s,power_W", t, c["motor_active_power_W"]),
        "surface": _write(d / "surface.csv", "position_m,load_N",
                          c["polished_rod_position_m"], c["polished_rod_load_N"]),
        # the case: columns that name a downhole card
        "downhole": _write(d / "downhole.csv", "downhole_position_m,downhole_load_N",
                           c["plunger_position_m"], c["plunger_load_N"]),
    }


def _same(a: dict, b: dict):
    assert a["state"] == b["state"] and a["model"]["name"] == b["model"]["name"]
    assert set(a["probabilities"]) == set(b["probabilities"])
    for k, v in a["probabilities"].items():
        assert b["probabilities"][k] == pytest.approx(v, abs=1e-9)


def test_cli_api_and_rest_give_the_same_answer(files):
    fastapi = pytest.importorskip("fastapi")  # noqa: F841
    from fastapi.testclient import TestClient

    from rodpump.app.jobs import WorkerPool
    from rodpump.app.server import create_app

    pool = WorkerPool(1, max_queue=8, keep=8, max_wall_s=120.0).start()
    try:
        assert pool.wait_ready(300)
        app = create_app(pool=pool)
        # as the GUI: the server's own host and the session token of its page
        with TestClient(app, base_url="http://127.0.0.1",
                        headers={"X-Rodpump-Token": app.state.token}) as client:
            for name, f in files.items():
                api = rodpump.diagnose(f).to_dict()
                r = _cli("predict", "--json", f)
                assert r.returncode == 0, r.stderr
                cli = json.loads(r.stdout)
                rest = client.post("/api/diagnose", files={"file": (f.name, f.read_bytes(),
                                                                    "text/csv")})
                assert rest.status_code == 200, rest.text
                rest = rest.json()["result"]["diagnosis"]
                _same(api, cli)
                _same(api, rest)
                if name == "downhole":        # read as a pump card on every path
                    assert api["card_kind"] == cli["card_kind"] == rest["card_kind"] == "pump"
                    assert api["model"]["name"] == "builtin:pump-card"
    finally:
        pool.shutdown()


def test_a_reversed_pump_card_scores_the_same_on_both_paths(runs):
    from rodpump.analysis.diagnose import diagnose_pump_card
    from rodpump.diagnosis.card_kind import diagnose_card

    c = runs["fluid_pound"]
    x, F = np.asarray(c["plunger_position_m"]), np.asarray(c["plunger_load_N"])
    ref = diagnose_card(x, F, "pump")[0]
    for xx, FF in ((x, F), (x[::-1], F[::-1])):
        for d in (diagnose_pump_card(xx, FF), diagnose_card(xx, FF, "pump")[0],
                  rodpump.diagnose(position_m=xx, load_N=FF, card_kind="pump")):
            assert d.state == ref.state and d.model["name"] == "builtin:pump-card"
            assert d.confidence == pytest.approx(ref.confidence, abs=1e-9)


def _record(c, n_cycles, phase, per_cycle, noise=0.0, seed=0):
    """A wattmeter record of ``n_cycles`` cycles of the run ``c`` (no crank angle),
    starting at ``phase`` of the cycle, ``per_cycle`` samples a cycle."""
    t = np.asarray(c["t_s"], float) - c["t_s"][0]
    p = np.asarray(c["motor_active_power_W"], float)
    T = float(t[-1]) * len(t) / (len(t) - 1)
    ts = np.arange(int(round(n_cycles * per_cycle))) * (T / per_cycle)
    tt = np.concatenate([t, [T]])
    pp = np.concatenate([p, [p[0]]])
    x = np.interp(((ts / T + phase) % 1.0) * T, tt, pp)
    if noise:
        x = x + np.random.default_rng(seed).normal(0.0, noise * np.ptp(p), x.size)
    return ts, x


def test_two_cycles_of_fluid_pound_without_crank_angle_are_fluid_pound(runs):
    """The issue's failure: about two cycles of power without crank angle were read as one
    cycle and answered hitting_bottom (1.00)."""
    t1, p1 = _record(runs["fluid_pound"], 1, 0.0, 200)
    one = rodpump.diagnose(t_s=t1, power_W=p1)
    for n in (2.0, 3.0):
        t, p = _record(runs["fluid_pound"], n, 0.3, 200)
        d = rodpump.diagnose(t_s=t, power_W=p)
        assert d.best_state == one.best_state == "fluid_pound"
        assert d.cycle["n_used"] == int(n) and d.cycle["n_cycles"] == pytest.approx(n, abs=0.02)
        assert any("cycles in the record" in s for s in d.notes)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(n=st.sampled_from([1.0, 1.5, 2.0, 2.5, 5.0]), phase=st.floats(0.0, 0.999),
       per_cycle=st.integers(60, 300), which=st.sampled_from(["normal", "fluid_pound"]))
def test_the_answer_does_not_depend_on_record_length_phase_or_sampling(runs, n, phase,
                                                                       per_cycle, which):
    """Against one cycle from phase 0 at the same sampling: the probabilities within 0.2
    (record length and start); against one cycle sampled 200 times: the same state where
    that answer is clear (its two best states 0.1 apart; seed-default's normal curve is a
    close call between states for the shipped models, whose probabilities move with the
    sampling itself)."""
    t, p = _record(runs[which], n, phase, per_cycle, noise=0.005, seed=per_cycle)
    d = rodpump.diagnose(t_s=t, power_W=p)
    same = rodpump.diagnose(*(), **dict(zip(("t_s", "power_W"),
                                            _record(runs[which], 1, 0.0, per_cycle),
                                            strict=True)))
    diff = max(abs(d.probabilities[k] - v) for k, v in same.probabilities.items())
    assert diff < 0.2, (d.cycle, d.notes, diff)
    t1, p1 = _record(runs[which], 1, 0.0, 200)
    ref = rodpump.diagnose(t_s=t1, power_W=p1)
    top = sorted(ref.probabilities.values(), reverse=True)
    if top[0] - top[1] > 0.1:
        assert d.best_state == ref.best_state, (d.cycle, d.notes)
    assert d.cycle["period_s"] == pytest.approx(ref.cycle["period_s"], rel=0.03)
    assert d.cycle["n_used"] == max(1, int(np.floor(n + 0.06)))


def test_the_record_length_property_is_not_vacuous(runs):
    """The fluid-pound run is answered clearly (its two best states further apart than the
    0.1 the check above asks, by a margin the 0.5 % noise cannot close), so the state check
    above applies to it."""
    t1, p1 = _record(runs["fluid_pound"], 1, 0.0, 200)
    d = rodpump.diagnose(t_s=t1, power_W=p1)
    top = sorted(d.probabilities.values(), reverse=True)
    assert d.best_state == "fluid_pound" and top[0] - top[1] > 0.3


def test_less_than_one_cycle_is_refused_with_the_spm(runs):
    c = runs["normal"]
    T = float(c["t_s"][-1] - c["t_s"][0])
    t, p = _record(c, 0.6, 0.0, 200)
    with pytest.raises(ParameterError, match="less than one cycle"):
        rodpump.diagnose(t_s=t, power_W=p, spm=60.0 / T)
    # without the SPM: refused when the ends do not meet, noted when they nearly do
    from rodpump.diagnosis.cycle import CLOSE_NOTE, CLOSE_REFUSE, closure_jump

    for phase in np.linspace(0.0, 0.95, 20):
        t, p = _record(c, 0.6, phase, 200)
        j = closure_jump(t, p)
        if j > CLOSE_REFUSE:
            with pytest.raises(ParameterError, match="does not close"):
                rodpump.diagnose(t_s=t, power_W=p)
        elif j > CLOSE_NOTE:
            assert any("may not be one whole cycle" in s
                       for s in rodpump.diagnose(t_s=t, power_W=p).notes)
    assert max(closure_jump(*_record(c, 0.6, ph, 200)) for ph in np.linspace(0, 0.95, 20)) \
        > CLOSE_REFUSE


@pytest.mark.parametrize("what, scale, msg", [
    ("load", 1e30, "load = "), ("position", 1e300, "position range = "),
    ("position", 1e-12, "position range = "), ("power", 1e30, "power = "),
    ("time", 1e15, "period = ")])
def test_impossible_magnitudes_are_refused_naming_the_quantity(runs, what, scale, msg):
    c = runs["normal"]
    x = np.asarray(c["polished_rod_position_m"]) * (scale if what == "position" else 1.0)
    F = np.asarray(c["polished_rod_load_N"]) * (scale if what == "load" else 1.0)
    t = (np.asarray(c["t_s"]) - c["t_s"][0]) * (scale if what == "time" else 1.0)
    P = np.asarray(c["motor_active_power_W"]) * (scale if what == "power" else 1.0)
    with pytest.raises(ParameterError) as e:
        if what in ("load", "position"):
            rodpump.diagnose(position_m=x, load_N=F)
        else:
            rodpump.diagnose(t_s=t, power_W=P)
    m = str(e.value)
    assert msg in m and "outside the allowed range" in m and "\n" not in m
    if what in ("load", "position"):        # the same check, word for word, as analyze's
        from rodpump.analysis.card import Card

        with pytest.raises(ParameterError) as e2:
            Card(x, F, source="card")
        assert str(e2.value) == m


def test_every_builtin_model_resolves_by_name_on_the_cli(files, tmp_path):
    r = _cli("predict", "--json", "--model", "builtin:pump-card", files["downhole"])
    assert r.returncode == 0, r.stderr
    o = json.loads(r.stdout)
    assert o["model"]["name"] == "builtin:pump-card" and o["card_kind"] == "pump"
    r = _cli("predict", "--model", "builtin:known-well", files["power"])
    assert r.returncode == 2 and "--well" in r.stderr and len(r.stderr.splitlines()) == 1
    r = _cli("predict", "--model", "builtin:card-kind", files["surface"])
    assert r.returncode == 2 and "--card-kind" in r.stderr and len(r.stderr.splitlines()) == 1


def test_fillage_and_state_disagreeing_are_said(runs):
    """A pumped-off analysis (fillage 0.60) beside a normal answer gets a note; agreeing
    figures get none."""
    from rodpump.analysis.diagnose import diagnose_pump_card

    c = runs["normal"]
    x, F = np.asarray(c["plunger_position_m"]), np.asarray(c["plunger_load_N"])
    d = diagnose_pump_card(x, F)
    assert d.best_state == "normal"
    assert d.consistency["from"] == "the pump card" and d.consistency["agrees"]
    assert d.consistency["fillage"] > 0.85
    off = diagnose_pump_card(x, F, analysis={"fillage": 0.60, "fluid_load_N": float(np.ptp(F)),
                                             "load_range_N": float(np.ptp(F))})
    assert not off.consistency["agrees"]
    assert any("fillage 0.60" in s and "disagree" in s for s in off.notes)
    fp = runs["fluid_pound"]
    d2 = diagnose_pump_card(np.asarray(fp["plunger_position_m"]),
                            np.asarray(fp["plunger_load_N"]))
    assert d2.best_state == "fluid_pound" and d2.consistency["fillage"] < 0.85
    assert d2.consistency["agrees"]


def test_every_answer_names_its_model_and_checks(files):
    for f in files.values():
        d = rodpump.diagnose(f)
        assert d.model["name"].startswith("builtin:") and d.model["classes"]
        assert d.model["package_version"]
        assert d.model["training_manifest_sha256"] or d.model["training_physics_hash"]
        assert any("outside" not in c and ("range" in c or "in [" in c) for c in d.checks)
        assert d.cycle["found_by"]


def _resampled_card(x, F, phase, n, cycles=1.0):
    """``cycles`` strokes of the card, started at ``phase`` of its samples and resampled to
    ``n`` samples a cycle."""
    m = x.size
    u = (phase * m + np.arange(int(round(cycles * n))) * m / n) % m
    idx = np.arange(m + 1)
    return (np.interp(u, idx, np.concatenate([x, x[:1]])),
            np.interp(u, idx, np.concatenate([F, F[:1]])))


@settings(max_examples=16, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(phase=st.floats(0.0, 0.999), n=st.integers(100, 400), reverse=st.booleans(),
       which=st.sampled_from(["surface", "pump"]),
       cycles=st.sampled_from([1.0, 1.5, 2.0, 2.5, 5.0]))
def test_a_card_answer_does_not_depend_on_length_start_sampling_or_direction(
        runs, phase, n, reverse, which, cycles):
    c = runs["fluid_pound"]
    key = ("polished_rod_position_m", "polished_rod_load_N") if which == "surface" else \
        ("plunger_position_m", "plunger_load_N")
    x, F = np.asarray(c[key[0]], float), np.asarray(c[key[1]], float)
    ref = rodpump.diagnose(position_m=x, load_N=F)
    x2, F2 = _resampled_card(x, F, phase, n, cycles)
    if reverse:
        x2, F2 = x2[::-1], F2[::-1]
    d = rodpump.diagnose(position_m=x2, load_N=F2)
    assert d.best_state == ref.best_state and d.extra["card_kind"] == ref.extra["card_kind"]
    if cycles >= 2.5:             # every complete cycle of the record is used
        assert d.cycle["n_used"] >= int(cycles) - 2     # (the reader drops a bottom at the end)


@settings(max_examples=60, deadline=None)
@given(kind=st.sampled_from(["power", "card"]), n=st.integers(0, 300),
       scale=st.sampled_from([1e-300, 1e-12, 1e-3, 1.0, 1e3, 1e30, 1e300]),
       bad=st.sampled_from([None, np.nan, np.inf, -np.inf]), seed=st.integers(0, 2**16))
def test_fuzz_diagnose_answers_or_refuses_in_one_line(kind, n, scale, bad, seed):
    """Random arrays of any length and magnitude, with missing or infinite samples: a
    Diagnosis with finite probabilities summing to 1, or one ParameterError line."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=n).cumsum() * scale
    b = (np.sin(np.linspace(0, 2 * np.pi, n)) + 0.1 * rng.normal(size=n)) * scale
    if bad is not None and n:
        b[rng.integers(n)] = bad
    try:
        if kind == "power":
            d = rodpump.diagnose(t_s=np.sort(np.abs(a)), power_W=b)
        else:
            d = rodpump.diagnose(position_m=np.sin(np.linspace(0, 2 * np.pi, n)) * scale + a * 0,
                                 load_N=b)
    except ParameterError as e:
        assert "\n" not in str(e) and str(e)
        return
    P = np.array(list(d.probabilities.values()))
    assert np.all(np.isfinite(P)) and P.sum() == pytest.approx(1.0, abs=1e-6)


def test_a_record_that_may_be_one_cycle_or_two_says_so():
    """One cycle whose two power humps differ by 15 %: its halves almost repeat, so it may
    be one cycle of 8 s or two of 4 s.  Without the SPM the answer says so (and stands only
    if both readings agree); with the SPM the period is the SPM's."""
    t = np.arange(0.0, 8.0, 0.02)
    ph = t / 8.0
    p = (1e4 + 5e3 * np.exp(-((ph - 0.25) / 0.08) ** 2)
         + 4.25e3 * np.exp(-((ph - 0.75) / 0.08) ** 2))
    d = rodpump.diagnose(t_s=t, power_W=p)
    assert d.cycle["found_by"] == "ambiguous"
    assert any("may be one cycle or 2.00 cycles" in s for s in d.notes)
    assert any("either way" in s for s in d.notes) or d.state == "uncertain"
    for spm, n in ((7.5, 1), (15.0, 2)):
        d = rodpump.diagnose(t_s=t, power_W=p, spm=spm)
        assert d.cycle["n_used"] == n and d.cycle["found_by"].startswith("SPM")
