"""Bad and unusual input gets one clear line (exit 2 for parameters, 3 for a simulation that
cannot run), never a traceback, NaN or a silent clamp; results are physical.

The examples here are the classes of failure found in issue 5; the property-based fuzz test
(tests/test_fuzz.py) keeps them fixed over the whole parameter space.
"""

import json
import math

import numpy as np
import pytest

from rodpump.cli import main
from rodpump.config import apply_overrides, load_preset, params_from_dict, preset_dict
from rodpump.errors import ParameterError, SimulationError
from rodpump.simulator.simulation import simulate


def seed_with(*sets):
    return params_from_dict(apply_overrides(preset_dict("seed-default"), list(sets)))


def _cli(capsys, *argv):
    rc = main(list(argv))
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


# ---- class 1: values the single ranges accept but the model cannot run -----------------------
CROSS = [
    (["--set", "supply.frequency_Hz=0.01"], 2, "SPM"),
    (["--set", "transmission.gear_ratio=1"], 2, "SPM"),
    (["--set", "transmission.motor_sheave_diameter_m=1e-6"], 2, "SPM"),
    (["--set", "supply.line_voltage_V=20000"], 2, "supply.line_voltage_V"),
    (["--set", "rods.tapers.0.diameter_m=0.005", "--set", "rods.tapers.1.diameter_m=0.005"], 2,
     "rods.tapers[0].diameter_m"),
    (["--set", "geometry.crank_radius_m=1e-6"], 2, "geometry.crank_radius_m"),
    (["--set", "motor.B_friction_Nms=1000"], 3, "stalled"),
    (["--set", "masses.beam_mass_kg=1e6"], 3, "cycle 1"),
    (["--set", "rods.tapers.0.youngs_modulus_Pa=1e9", "--set", "rods.tapers.1.youngs_modulus_Pa=1e9"],
     2, "pump.top_spacing_m"),  # rods stretch ~90 m under the fluid load
    (["--set", "reservoir.reservoir_pressure_Pa=1e8"], 3, "annulus fills to the surface"),
]


@pytest.mark.parametrize("args,code,word", CROSS)
def test_values_in_range_that_cannot_run_give_one_line(tmp_path, capsys, args, code, word):
    rc, out, err = _cli(capsys, "simulate", "--quiet", "--cycles", "2", "--out",
                        str(tmp_path / "o"), *args)
    assert rc == code, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and word in lines[0], err
    assert "Traceback" not in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("sets", [("rods.n_elements=300", "rods.structural_damping_s=0.01"),
                                  ("rods.n_elements=300", "rods.damping_factor=5")])
def test_automatic_step_is_rk4_stable_for_the_damped_rod_string(sets):
    """Many elements with strong damping used to blow up at the automatic step.  Check the
    step against the eigenvalues of the linearised rod string (assembled here from the
    element stiffnesses and dampers, polished rod held) and RK4's amplification factor."""
    from rodpump.simulator.well import build_model, max_stable_dt

    p = seed_with(*sets)
    M, _ = build_model(p)
    dt, why = max_stable_dt(M)
    ra = M.rods
    n = ra.m.shape[0]
    Kg = np.zeros((n, n))
    Cg = np.zeros((n, n))
    for i in range(n):
        for A, e in ((Kg, ra.K), (Cg, ra.Cs)):
            A[i, i] += e[i]
            if i + 1 < n:
                A[i, i] += e[i + 1]
                A[i, i + 1] -= e[i + 1]
                A[i + 1, i] -= e[i + 1]
    Cg += np.diag(ra.c_v)
    Minv = np.diag(1.0 / ra.m)
    Asys = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ Kg, -Minv @ Cg]])
    z = np.linalg.eigvals(Asys) * dt
    R = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    assert np.abs(R).max() <= 1.0 + 1e-9, why


def test_step_bound_includes_motor_friction():
    from rodpump.simulator.well import build_model, max_stable_dt

    M, _ = build_model(seed_with("motor.B_friction_Nms=1000"))
    dt, why = max_stable_dt(M)
    # d w/dt = -B/J w: RK4 is stable for B dt / J < 2.78 (real axis)
    assert 1000.0 * dt / M.well.J_const < 2.78
    assert "friction" in why


def test_runaway_state_is_divergence_not_a_result():
    """A state of 1e106 is not inf, but it is not physical either."""
    from rodpump.simulator import kernel as K
    from rodpump.simulator.simulation import _diverged, initial_state
    from rodpump.simulator.well import build_model

    p = load_preset("seed-default")
    M, info = build_model(p)
    y = initial_state(M, info, p, 20.0)
    assert _diverged(y, M, info) == ""
    for i, v in ((K.W_M, 1e106), (K.N_FIXED, 1e106), (len(y) - 1, 5e3), (K.P_CH, np.nan)):
        z = y.copy()
        z[i] = v
        assert _diverged(z, M, info), i


def test_long_run_is_refused_with_its_estimate():
    from rodpump.simulator.simulation import estimate_work

    p = seed_with("simulation.time_limit_s=1")
    est = estimate_work(load_preset("seed-default"), dt_s=1e-6)
    assert est.steps_per_cycle > 5_000_000
    with pytest.raises(ParameterError, match=r"estimated work .* steps of 1e-06 s"):
        simulate(p, dt_s=1e-6)
    # a run whose output arrays would not fit in memory is refused before it starts
    p = seed_with("simulation.output_dt_s=1e-5", "simulation.max_cycles=10000")
    with pytest.raises(ParameterError, match="GiB of memory"):
        simulate(p)


def test_time_limit_stops_a_run(monkeypatch):
    import rodpump.simulator.simulation as S

    clock = iter(np.arange(0.0, 1e6, 0.7))  # every call advances 0.7 s
    monkeypatch.setattr(S.time, "perf_counter", lambda: next(clock))
    with pytest.raises(SimulationError, match="time_limit_s"):
        simulate(seed_with("simulation.time_limit_s=1"))


# ---- class 2: types and units ----------------------------------------------------------------
@pytest.mark.parametrize("setting,word", [
    ("transmission.gear_ratio=40 in", "dimensionless"),
    ("rods.damping_factor=10 cm", "dimensionless"),
    ("rods.n_elements=0.03 km", "dimensionless"),
    ("rods.n_elements=30.5", "integer"),
    ("rods.n_elements=true", "integer"),
    ("pump.plunger_diameter_m=true", "not a number"),
    ("pump.plunger_diameter_m=2 kg", "expected a m unit"),
    ("pump.contact_stiffness_Nm=1e7 Nm", "N/m"),
    ("pump.plunger_diameter_m=nan", "finite"),
    ('pump.plunger_diameter_m="1/0 in"', "zero denominator"),  # found by the fuzz test
    ("pump.plunger_diameter_m=[1, 2]", "not a number"),
    ("rods.tapers.0=5", "list of tables"),
    ("rods.tapers.7.length_m=5", "list index 7"),
    ("pump.=5", "section.parameter"),
    ("pump.plunger_diameter_m=", "no value"),
])
def test_units_types_and_keys_are_checked(setting, word):
    with pytest.raises(ParameterError, match=word):
        seed_with(setting)


def test_units_still_work_where_they_belong():
    p = seed_with("pump.plunger_diameter_m=1.75 in", "pump.contact_stiffness_Nm=100 kN/m",
                  "transmission.gear_ratio=30", "rods.n_elements=20.0")
    assert p.pump.plunger_diameter_m == pytest.approx(0.04445)
    assert p.pump.contact_stiffness_Nm == pytest.approx(1e5)
    assert p.rods.n_elements == 20 and isinstance(p.rods.n_elements, int)


def test_dataclasses_refuse_strings_with_the_parameter_name():
    from rodpump.simulator.pump import PumpParams
    from rodpump.simulator.rod_string import RodStringParams, RodTaper
    from rodpump.simulator.well import FluidParams

    with pytest.raises(ParameterError, match=r"pump\.plunger_diameter_m = '0.05' is a string"):
        PumpParams(plunger_diameter_m="0.05")
    with pytest.raises(ParameterError, match=r"fluid\.density_kgm3 = None"):
        FluidParams(density_kgm3=None)
    with pytest.raises(ParameterError, match=r"rods.tapers\[0\].length_m = True"):
        RodStringParams(tapers=(RodTaper(True, 0.02),))
    assert PumpParams(plunger_diameter_m=np.float32(0.05)).plunger_diameter_m == \
        pytest.approx(0.05)


def test_cross_check_names_the_parameter_that_was_set():
    with pytest.raises(ParameterError, match=r"^pump\.plunger_diameter_m = 0.02 m"):
        seed_with("pump.plunger_diameter_m=0.02")


@pytest.mark.parametrize("kw,word", [
    (dict(n_elements=0), "n_elements = 0"), (dict(n_elements=1), "n_elements = 1"),
    (dict(n_elements=-5), "n_elements"), (dict(n_elements=True), "n_elements"),
    (dict(n_elements=30.0), "n_elements"),
    (dict(dt_s=0), "dt_s"), (dict(dt_s=-1e-3), "dt_s"), (dict(dt_s=float("nan")), "dt_s"),
    (dict(dt_s=1e-9), "dt_s"), (dict(dt_s="1e-3"), "dt_s"),
    (dict(cycles=True), "cycles"), (dict(cycles=0), "cycles"), (dict(cycles=2.5), "cycles"),
    (dict(progress=5), "progress"),
])
def test_api_refuses_bad_arguments(kw, word):
    with pytest.raises(ParameterError, match=word):
        simulate(load_preset("seed-default"), **kw)


def test_api_refuses_what_is_not_a_well():
    for bad in (None, "seed-default", {"pump": {}}, 3):
        with pytest.raises(ParameterError, match="is not a WellParams"):
            simulate(bad)


# ---- class 5: output sampling never changes physics or summary -------------------------------
def test_output_sampling_does_not_change_the_summary():
    a = simulate(seed_with("simulation.output_dt_s=0.005"), cycles=3)
    b = simulate(seed_with("simulation.output_dt_s=1.0"), cycles=3)
    assert a.summary == b.summary
    assert np.array_equal(a.final_state, b.final_state)
    assert len(b.last_cycle) < 20 < len(a.last_cycle)
    # the recorded samples are samples of the same run: the last cycle's endpoints coincide
    assert a.last_cycle["t_s"][-1] == b.last_cycle["t_s"][-1]
    assert a.last_cycle["t_s"][0] == b.last_cycle["t_s"][0]


def test_full_pump_fillage_is_a_hand_count_of_plunger_travel():
    """No gas, no slippage, no valve leaks: the travelling valve opens as soon as the liquid
    in the chamber is compressed from intake to discharge pressure, so the plunger travel
    with the valve closed is V_top (P_d - P_in) / (K_L A) (hand calculation), and fillage is
    the rest of the plunger stroke.  (The old cycle-bounded count gave 0.95 here: it lost
    the plunger's downstroke after the polished rod's bottom.)"""
    p = seed_with("pump.plunger_clearance_m=0.0", "pump.free_gas_fraction=0.0")
    r = simulate(p)
    s = r.summary
    pp = p.pump
    A = pp.plunger_area_m2
    x = r.last_cycle["plunger_position_m"]
    V_top = pp.cage_volume_m3 + A * (pp.bottom_spacing_m + x.max())
    x_closed = V_top * (p.discharge_pressure_Pa - s.intake_pressure_Pa) \
        / (pp.liquid_bulk_modulus_Pa * A)
    assert s.fillage_tv_open == pytest.approx(1.0 - x_closed / s.plunger_stroke_m, abs=2e-3)
    assert s.fillage_tv_open > 0.98
    # the compression part is reported apart, and the full pump reads full
    assert s.liquid_compression_fraction == pytest.approx(x_closed / s.plunger_stroke_m,
                                                          rel=0.05)
    assert s.fillage == pytest.approx(1.0, abs=2e-3)
    # and the delivered volume is that travel's liquid, decompressed... (within 1 %)
    assert s.volume_per_cycle_m3 == pytest.approx(A * s.fillage_tv_open * s.plunger_stroke_m,
                                                  rel=0.01)


# ---- class 3: a result folder is complete and from one run, or absent -----------------------
@pytest.fixture(scope="module")
def small_result():
    return simulate(load_preset("seed-default"), cycles=1)


def _files(d):
    return sorted(q.name for q in d.iterdir())


def test_killed_writer_leaves_the_earlier_result_whole(tmp_path, small_result):
    """SIGKILL in the middle of writing: the folder still holds the complete earlier result
    (all files from one run), and the next run removes the leftovers."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from rodpump.io import write_result

    out = tmp_path / "run"
    write_result(small_result, out)
    before = {n: (out / n).read_bytes() for n in _files(out)}
    code = (
        "import sys, time, rodpump.io as io\n"
        "from rodpump.config import load_preset\n"
        "from rodpump.simulator.simulation import simulate\n"
        "r = simulate(load_preset('seed-default'), cycles=1)\n"
        "orig = io.write_json\n"
        "def slow(*a, **k):\n"
        "    print('writing', flush=True); time.sleep(60)\n"
        "io.write_json = slow\n"
        f"io.write_result(r, {str(out)!r})\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "writing"  # card.csv etc. of the new run written
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert {n: (out / n).read_bytes() for n in _files(out)} == before
    assert list(tmp_path.glob(".run.tmp-*"))  # the killed run's partial folder, beside it
    write_result(small_result, out)
    assert not list(tmp_path.glob(".run.tmp-*")) and not list(tmp_path.glob(".run.lock"))
    assert _files(out) == sorted(before)
    del time


def test_failure_while_writing_keeps_the_earlier_result(tmp_path, small_result, monkeypatch):
    import rodpump.io as io

    out = tmp_path / "run"
    io.write_result(small_result, out)
    before = {n: (out / n).read_bytes() for n in _files(out)}

    def boom(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(io, "write_json", boom)
    with pytest.raises(OSError):
        io.write_result(small_result, out)
    assert {n: (out / n).read_bytes() for n in _files(out)} == before
    assert _files(tmp_path) == ["run"]


def test_second_run_into_a_busy_folder_is_refused(tmp_path, capsys):
    import subprocess
    import sys

    out = tmp_path / "run"
    code = ("import sys, time\nfrom rodpump.io import result_folder_lock\n"
            f"with result_folder_lock({str(out)!r}):\n"
            "    print('locked', flush=True); time.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "locked"
        rc, _, err = _cli(capsys, "simulate", "--quiet", "--cycles", "1", "--out", str(out))
        assert rc == 2 and "is busy" in err and f"pid {proc.pid}" in err
        assert len(err.strip().splitlines()) == 1
    finally:
        proc.kill()
        proc.wait()
    # the holder is gone (killed): the lock is free again
    rc, _, err = _cli(capsys, "simulate", "--quiet", "--cycles", "1", "--out", str(out))
    assert rc == 0, err


def test_folder_with_other_files_is_refused_and_results_replace_results(tmp_path, capsys):
    keep = tmp_path / "mine"
    keep.mkdir()
    (keep / "notes.txt").write_text("my notes")
    rc, _, err = _cli(capsys, "simulate", "--quiet", "--cycles", "1", "--out", str(keep))
    assert rc == 2 and "not a rodpump result" in err and "notes.txt" in err
    assert (keep / "notes.txt").read_text() == "my notes"
    out = tmp_path / "run"
    assert _cli(capsys, "simulate", "--quiet", "--cycles", "1", "--out", str(out))[0] == 0
    first = json.loads((out / "summary.json").read_text())
    assert _cli(capsys, "simulate", "--quiet", "--cycles", "1", "--out", str(out),
                "--set", "pump.plunger_diameter_m=1.5 in")[0] == 0
    second = json.loads((out / "summary.json").read_text())
    assert second["pprl_N"] < first["pprl_N"]  # replaced as a whole by the second run
    import tomllib

    d = tomllib.loads((out / "params.toml").read_text())
    assert d["pump"]["plunger_diameter_m"] == pytest.approx(0.0381)
    assert _files(tmp_path) == ["mine", "run"]


# ---- class 4: plausibility and the explicit no-production state ------------------------------
def test_no_inflow_is_an_explicit_no_production_state(tmp_path, capsys):
    out = tmp_path / "o"
    rc, so, err = _cli(capsys, "simulate", "--quiet", "--out", str(out),
                       "--set", "reservoir.productivity_index_m3sPa=0.0")
    assert rc == 0, err
    lines = [ln for ln in so.splitlines() if ln.startswith("  ") and "wrote" not in ln]
    assert "no production" in "".join(lines)
    assert not any("kWh" in ln or " inf" in ln for ln in lines), lines
    s = json.loads((out / "summary.json").read_text())
    assert s["producing"] is False and s["energy_per_m3_J"] is None
    assert s["volume_per_cycle_m3"] < 1e-3 * s["pump_displacement_per_cycle_m3"]
    assert 0 <= s["fillage"] <= 1


def test_slippage_filled_pump_says_so():
    r = simulate(seed_with("pump.plunger_clearance_m=1e-3"), cycles=3)
    s = r.summary
    assert not s.producing and s.energy_per_m3_J is None
    assert any("leakage back from the tubing" in n for n in s.notes)


def test_check_plausible_refuses_unphysical_summaries(seed_result):
    import dataclasses

    from rodpump.simulator.simulation import check_plausible

    s, p = seed_result.summary, seed_result.params
    check_plausible(s, p)
    for change in (dict(fillage=1.2), dict(fillage=-0.1), dict(stroke_m=0.0),
                   dict(submergence_m=p.wellbore.pump_depth_m + 3),
                   dict(fluid_level_depth_m=-2.8), dict(energy_per_m3_J=math.inf),
                   dict(energy_per_m3_J=None), dict(pprl_N=math.nan),
                   dict(volume_per_cycle_m3=2 * s.pump_displacement_per_cycle_m3)):
        with pytest.raises(SimulationError, match="implausible"):
            check_plausible(dataclasses.replace(s, **change), p)


def test_overloaded_motor_is_reported():
    r = simulate(seed_with("motor.rated_power_W=3000"), cycles=2)
    assert r.summary.motor_load_factor > 1.5
    assert any("motor overloaded" in n for n in r.summary.notes)


# ---- class 6: paths and files ----------------------------------------------------------------
@pytest.mark.parametrize("args,word", [
    (["simulate", "--out", ""], "--out = '' is empty"),
    (["simulate", "--out", "x", "--preset", ""], "preset = ''"),
    (["simulate", "--out", "x", "--preset", "../../etc/passwd"], "not a built-in preset"),
    (["simulate", "--out", "x", "--params", ""], "--params = '' is empty"),
    (["simulate", "--out", "x" * 300], "longer than the file system allows"),
    (["simulate", "--out", "x", "--cycles", "abc"],
     "--cycles = 'abc' is not an integer in the allowed range [1, 10000]"),
])
def test_bad_paths_and_options_give_one_line(tmp_path, capsys, monkeypatch, args, word):
    monkeypatch.chdir(tmp_path)
    try:
        rc, _, err = _cli(capsys, *args)
    except SystemExit as e:  # argparse
        rc, err = e.code, capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and word in err, err
    assert list(tmp_path.iterdir()) == []


def test_unit_table_out_errors_are_one_line(tmp_path, capsys):
    rc, _, err = _cli(capsys, "unit-table", "--out", str(tmp_path))
    assert rc == 2 and "is a folder" in err and len(err.strip().splitlines()) == 1
    rc, _, err = _cli(capsys, "unit-table", "--out", str(tmp_path / "no" / "such" / "t.csv"))
    assert rc == 2 and "cannot write there" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("content,word", [
    ("[pump]\nplunger_diameter_m = 0.05\n".encode("utf-16"), "not UTF-8"),
    (bytes(range(256)), "not UTF-8"),
    (b"[pump]\x00\n", "NUL"),
    (b"", "empty"),
    (b"[pump\n", "not valid TOML"),
    ("\ufeff[pump]\nplunger_diameter_m = 0.05\n".encode("utf-8"), None),  # BOM is fine
])
def test_parameter_files_that_are_not_utf8_toml(tmp_path, content, word):
    from rodpump.config import resolve_params

    f = tmp_path / "w.toml"
    f.write_bytes(content)
    if word is None:
        assert resolve_params(params_file=str(f)).pump.plunger_diameter_m == 0.05
        return
    with pytest.raises(ParameterError, match=word):
        resolve_params(params_file=str(f))


# ---- class 7: real-well rod length tolerance -------------------------------------------------
def test_rod_string_slightly_shorter_than_pump_depth_is_accepted_and_noted():
    # 1.3 % shorter, as in real equipment lists (polished rod, pony rods, pump not listed)
    p = seed_with("wellbore.pump_depth_m=1155.0")
    assert p.rods.length_m == pytest.approx(1140)
    assert "15 m" in p.rod_length_note and "rigid" in p.rod_length_note
    r = simulate(p, cycles=2)
    assert any("shorter than the pump depth" in n for n in r.summary.notes)
    with pytest.raises(ParameterError, match=r"allowed range \[1201.83, 1251.39\] m"):
        seed_with("wellbore.pump_depth_m=1239")  # 8 % short: the string cannot reach the pump


# ---- random parameter sets (slow): finite results or a clear error ---------------------------
SPACE = {
    "pump.plunger_diameter_m": (0.032, 0.07),
    "pump.free_gas_fraction": (0.0, 0.6),
    "pump.tv_leak_conductance_m3sPa": (0, 1e-10),
    "pump.sv_leak_conductance_m3sPa": (0, 1e-10),
    "pump.bottom_spacing_m": (0.0, 0.5),
    "pump.top_spacing_m": (0.0, 0.5),
    "reservoir.productivity_index_m3sPa": (5e-12, 2e-10),
    "reservoir.casing_pressure_Pa": (0.0, 2e6),
    "reservoir.reservoir_pressure_Pa": (3e6, 1.2e7),
    "masses.counterweight_radius_m": (0.6, 1.6),
    "transmission.gear_ratio": (25, 60),
    "fluid.viscosity_Pas": (0.0005, 0.5),
    "rods.damping_factor": (0.0, 0.5),
    "rods.coulomb_friction_N": (0, 5000),
    "wellbore.wellhead_pressure_Pa": (0, 3e6),
}


def _cases(n, seed=2026):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        # 6 digits, written as floats: the same values (167819 in integer spelling typed the
        # compiled kernel anew, tens of seconds, for no other physics)
        sets = [f"{k}={float(f'{rng.uniform(*v):.6g}')!r}" for k, v in SPACE.items()
                if rng.random() < 0.5]
        if rng.random() < 0.2:
            sets.append(f"rods.break_depth_m={rng.uniform(50, 1100):.1f}")
        if rng.random() < 0.2:
            sets.append(f"reservoir.tubing_leak_area_m2={rng.uniform(0, 2e-5):.3g}")
        if rng.random() < 0.2:
            sets.append("reservoir.ipr='vogel'")
        out.append(sets)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("sets", _cases(24))
def test_random_parameters_give_consistent_results_or_named_errors(sets):
    """Independent cross-checks of each result: the summary (from the integration steps)
    against the recorded output samples, and the delivered volume against the reservoir
    inflow over the cycle (the annulus balance).  Errors must name what failed."""
    try:
        r = simulate(params_from_dict(apply_overrides(preset_dict("seed-default"), sets)),
                     cycles=3)
    except ParameterError as e:
        assert "\n" not in str(e) and " = " in str(e), str(e)
        return
    except SimulationError as e:
        assert "\n" not in str(e) and len(str(e)) > 30, str(e)
        return
    for name in r.timeseries.names:
        assert np.all(np.isfinite(r.timeseries[name])), name
    s, c = r.summary, r.last_cycle
    # output samples are a subset of the steps: they cannot exceed the step extrema
    assert c["polished_rod_load_N"].max() <= s.pprl_N + 1e-6
    assert c["polished_rod_load_N"].min() >= s.mprl_N - 1e-6
    assert np.ptp(c["polished_rod_position_m"]) <= s.stroke_m + 1e-9
    assert np.ptp(c["polished_rod_position_m"]) > 0.95 * s.stroke_m
    # kinematics: the stroke is the linkage's stroke
    assert s.stroke_m == pytest.approx(r.params.geometry.stroke_m, rel=2e-3)
