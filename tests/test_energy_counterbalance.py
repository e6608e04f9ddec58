"""Counterbalance study and the energy CLI against hand calculations and the simulator."""

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from rodpump.config import load_preset
from rodpump.energy import counterbalance
from rodpump.energy.counterbalance import (
    balance_figures,
    counterbalance_effect,
    radius_for_counterbalance_effect,
    radius_for_max_moment,
    structural_unbalance,
)
from rodpump.errors import ParameterError

G = 9.80665


@pytest.fixture(scope="module")
def study():
    return counterbalance(load_preset("seed-default"), n_points=7)


def test_optimum_near_seed_and_hand_rule(study, seed_result):
    # Fig. 1.19: about 1.25 m
    assert 1.15 < study.recommended.radius_m < 1.35
    # hand rule: ideal CBE = buoyant rod weight + half the fluid load on the plunger
    p = load_preset("seed-default")
    W_rf = sum(t.length_m * np.pi / 4 * t.diameter_m ** 2 * (t.density_kgm3 - p.fluid.density_kgm3)
               for t in p.rods.tapers) * G
    F_o = p.fluid_load_N(seed_result.summary.intake_pressure_Pa)
    assert study.recommended.counterbalance_effect_N == pytest.approx(W_rf + F_o / 2, rel=0.05)
    # never worse than the given position (the recommendation is simulated, not fitted)
    assert study.recommended.energy_J <= study.current.energy_J * (1 + 1e-4)


def test_gibbs_moment_equalises_peaks(study):
    """Gibbs' (3.7) moment from the current run predicts the radius of equal up/down
    peaks, i.e. the minimum peak torque of the sweep."""
    assert study.gibbs_radius_m == pytest.approx(study.optimum_radius_m["peak_torque"], rel=0.03)
    up = np.array([b.peak_torque_up_Nm for b in study.sweep])
    dn = np.array([b.peak_torque_down_Nm for b in study.sweep])
    R = np.array([b.radius_m for b in study.sweep])
    R_eq = np.interp(0.0, (up - dn)[::-1], R[::-1])     # up - dn falls with R
    assert study.gibbs_radius_m == pytest.approx(R_eq, rel=0.03)


def test_trend_of_fig_1_18(study):
    up = [b.energy_up_J for b in study.sweep]
    dn = [b.energy_down_J for b in study.sweep]
    assert np.all(np.diff(up) < 0) and np.all(np.diff(dn) > 0)


def test_k_ub_and_clf_signs(seed_result):
    b = balance_figures(seed_result)
    # seed-default at 1.4 m is overbalanced: downstroke peak current larger -> K_ub < 0
    assert b.k_ub < 0
    assert b.clf > 1.0
    # polished-rod power is below the electrical mean power (losses in between)
    assert 0 < b.polished_rod_power_W < seed_result.summary.mean_power_W


def test_field_terms_round_trip():
    p = load_preset("seed-default")
    cbe = counterbalance_effect(p)
    assert radius_for_counterbalance_effect(p, cbe) == pytest.approx(1.4, rel=1e-9)
    assert radius_for_max_moment(p, 4500 * G * 1.1) == pytest.approx(1.1, rel=1e-12)
    su = structural_unbalance(p)
    # the horsehead side is heavy: 600 kg horsehead at 2 m against 2000 kg beam (C to E),
    # so API 11E's B (force at the polished rod to hold the beam, + downward) is negative
    assert -600 * G < su < 0


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "rodpump.cli", "energy", *args],
                          capture_output=True, text=True, timeout=600)


def test_cli_optimize_flux_and_counterbalance(tmp_path):
    r = _cli("optimize-flux", "--out", str(tmp_path / "of"), "--quiet", "--steps", "120",
             "--levels", "30")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "of" / "summary.json").read_text())
    for k in ("energy_rated_flux_J", "energy_seed_trajectory_J", "energy_optimal_J",
              "saving_percent"):
        assert np.isfinite(s[k])
    assert s["energy_optimal_J"] <= s["energy_rated_flux_J"]
    assert "kernel runs" in s["source"]                      # Table 10 from the kernel
    assert [row["strategy"] for row in s["table"]] == ["rated", "seed", "optimal"]
    for row in s["table"]:
        assert abs(row["kernel_vs_model_percent"]) < 0.1
    assert (tmp_path / "of" / "kernel_runs.csv").exists()
    # a ready-to-run parameter file of the optimal schedule: the kernel run's parameters
    from rodpump.config import resolve_params

    q = resolve_params(None, str(tmp_path / "of" / "optimal-params.toml"), [])
    assert q.supply.kind == "vector"
    assert q.supply.flux_schedule == pytest.approx(s["flux_schedules"]["optimal"], abs=1e-9)
    r = _cli("flux-map", "--out", str(tmp_path / "fm"), "--quiet", "--torques", "12",
             "--speeds", "5", "--plot")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "fm" / "summary.json").read_text())
    assert s["brute_force_max_relative_deviation"] < 1e-6
    assert (tmp_path / "fm" / "flux_map.png").stat().st_size > 1000
    r = _cli("counterbalance", "--out", str(tmp_path / "cb"), "--quiet", "--radii",
             "1.1,1.25,1.4", "--preset", "seed-default", "--plot")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "cb" / "summary.json").read_text())
    for k in ("recommended_radius_m", "recommended_counterbalance_effect_N", "saving_percent"):
        assert np.isfinite(s[k])
    assert s["peak_torque_Nm"]["before"] > 0 and s["peak_torque_Nm"]["after"] > 0
    assert (tmp_path / "cb" / "counterbalance.png").stat().st_size > 1000
    r = _cli("speed-profile", "--out", str(tmp_path / "sp"), "--quiet", "--variations", "0.2",
             "--plot", "--units", "field")
    assert r.returncode == 0, r.stderr
    assert "kin-lb" in r.stdout and "bbl/d" in r.stdout and "kWh/bbl" in r.stdout
    assert (tmp_path / "sp" / "speed_profile.png").stat().st_size > 1000
    s = json.loads((tmp_path / "sp" / "summary.json").read_text())
    for k in ("energy_J", "saving_percent", "pprl_N"):
        assert np.isfinite(s[k])
    assert s["saving_percent"] >= 0.0


@pytest.mark.parametrize("args,needle", [
    (["optimize-flux", "--T-phi", "-1"], "--T-phi"),
    (["optimize-flux", "--levels", "1"], "--levels"),
    (["flux-map", "--torques", "1"], "--torques"),
    (["flux-map", "--max-torque", "-3"], "--max-torque"),
    (["flux-map", "--min-speed", "0"], "--min-speed"),
    (["counterbalance", "--cbe", "-5 lb"], "--cbe = -22.2411 N is outside the allowed range (0, 1e+07] N"),
    (["counterbalance", "--cbe", "5 m"], "--cbe"),
    (["counterbalance", "--radii", "1.0,2.0"], "--radii"),
    (["counterbalance", "--max-moment", "1 kNm", "--cbe", "1 kN"], "--cbe"),
    (["counterbalance", "--set", "masses.counterweight_mass_kg=0"], "counterweight_mass_kg"),
    (["speed-profile", "--variations", "0.9"], "--variations"),
    (["speed-profile", "--variations", "a,b"], "--variations"),
    (["speed-profile", "--set", "supply.kind='dc'"], "supply.kind"),
])
def test_cli_bad_input_is_one_line(tmp_path, capsys, args, needle):
    # the command line's own function, in this process (a refusal needs no interpreter of
    # its own; test_cli_optimize_flux_and_counterbalance runs the commands as processes)
    from rodpump.cli import main

    try:
        rc = main(["energy", *args, "--out", str(tmp_path / "x"), "--quiet"])
    except SystemExit as e:
        rc = e.code
    err = capsys.readouterr().err
    assert rc == 2
    assert needle in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_structural_unbalance_input_moves_the_counterbalance_effect(seed_params):
    """A given API 11E structural unbalance B (masses.structural_unbalance_N) is a force at
    the polished rod: the CBE changes by the same amount (beam near horizontal at the test
    position: within 1 %)."""
    from dataclasses import replace

    from rodpump.energy.counterbalance import counterbalance_effect, structural_unbalance

    cbe = {}
    for su in (0.0, 4000.0):
        q = replace(seed_params, masses=replace(seed_params.masses, structural_unbalance_N=su))
        assert structural_unbalance(q) == su
        cbe[su] = counterbalance_effect(q)
    # B > 0 (crank side heavy, API 11E sign) adds to what the structure balances
    assert cbe[4000.0] - cbe[0.0] == pytest.approx(4000.0, rel=0.01)


def test_counterbalance_can_be_called_again_through_the_package(study):
    # the package attribute stays the function after its submodule has been imported (it
    # used to become the module: "'module' object is not callable" on the second call)
    import rodpump.energy as energy
    import rodpump.energy.counterbalance  # noqa: F401

    assert callable(energy.counterbalance)
    radii = [b.radius_m for b in study.sweep[2:5]]
    first = energy.counterbalance(load_preset("seed-default"), radii=radii)
    second = energy.counterbalance(load_preset("seed-default"), radii=radii)
    assert first.recommended.radius_m == second.recommended.radius_m
    assert min(radii) <= second.recommended.radius_m <= max(radii)


@pytest.mark.slow
def test_cli_optimize_flux_as_is_on_a_grid_supply_runs_the_kernel(tmp_path):
    # the grid supply cannot set the flux: the load comes from the grid run, the trajectories
    # run on the vector drive of the same well (this exited 2 unless --no-kernel)
    r = _cli("optimize-flux", "--drive", "as-is", "--out", str(tmp_path / "of"), "--quiet",
             "--steps", "120", "--levels", "30")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "of" / "summary.json").read_text())
    assert s["supply"] == "grid" and "kernel runs" in s["source"]
    assert s["energy_optimal_J"] <= s["energy_rated_flux_J"]
    assert any("cannot set the flux" in n for n in s["notes"])
    assert (tmp_path / "of" / "optimal-params.toml").exists()


def test_counterbalance_figure_shows_a_minimum_of_a_fraction_of_a_per_cent():
    # 0.4 % between the sweep's ends and its minimum: the energy axis spans the data, not 0-80 kJ
    from types import SimpleNamespace

    from rodpump.energy.cli import _sweep_figure

    E = [80.0e3, 79.75e3, 79.68e3, 79.8e3, 80.1e3]
    sweep = [SimpleNamespace(radius_m=1.0 + 0.1 * i, energy_J=e, energy_up_J=0.6 * e,
                             energy_down_J=0.4 * e, peak_torque_Nm=30e3 + 1e3 * i)
             for i, e in enumerate(E)]
    st = SimpleNamespace(sweep=sweep, recommended=sweep[2], current=sweep[0],
                         saving_percent=0.4)
    fig = _sweep_figure(st, "test-well")
    lo, hi = fig.axes[0].get_ylim()
    assert lo <= min(E) / 1e3 and hi >= max(E) / 1e3
    assert hi - lo < 3 * (max(E) - min(E)) / 1e3
    assert "test-well" in fig._suptitle.get_text()


def test_study_to_dict_dataframe_and_repr(study):
    import json

    d = study.to_dict()
    json.dumps(d)
    assert d["recommended"]["radius_m"] == study.recommended.radius_m
    df = study.to_dataframe()
    assert len(df) == len(study.sweep) and "energy_J" in df.columns
    assert repr(study).startswith("CounterbalanceStudy(current_radius_m=1.4")


def test_speed_profile_command_takes_a_shape_a_direction_and_rebalances(tmp_path, capsys):
    """``energy speed-profile --shape bottom --direction -1 --rebalance``: the profile run
    at today's SPM with its counterweight at its own Gibbs radius (the radius where the
    up- and downstroke torque peaks of that run are equal, Eq. (3.7))."""
    from dataclasses import replace

    from rodpump.cli import main
    from rodpump.energy.counterbalance import balance_figures
    from rodpump.energy.speed import profile_shape
    from rodpump.simulator.simulation import simulate

    out = tmp_path / "sp"
    rc = main(["energy", "speed-profile", "--out", str(out), "--quiet", "--variations", "0.2",
               "--shape", "bottom", "--direction", "-1", "--rebalance"])
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["shape"] == "bottom" and s["direction"] == -1 and s["rebalanced"] is True
    base, row = s["rows"]
    assert base["counterweight_radius_m"] == pytest.approx(1.4)
    R = row["counterweight_radius_m"]
    assert abs(R - 1.4) > 0.02
    assert row["spm"] == pytest.approx(base["spm"], rel=0.01)
    # the radius is the Gibbs radius of the profile run at today's counterweight
    p = load_preset("seed-default")
    g = p.geometry.to_nt()
    u = ((g.phi_top - g.phi_bottom) % (2 * np.pi)) / (2 * np.pi)
    q = replace(p, supply=replace(p.supply, kind="vf",
                                  speed_profile=profile_shape("bottom", 0.2, -1, up_fraction=u)))
    R_g = balance_figures(simulate(q)).gibbs_max_moment_Nm / (9.80665 * p.masses.counterweight_mass_kg)
    assert R == pytest.approx(R_g, rel=1e-9)
    assert "faster at the bottom" in s["model"]


@pytest.mark.parametrize("kw, msg", [
    (dict(direction=True), "direction = True is not one of the allowed values +1, -1 (an integer)"),
    (dict(direction=1.0), "direction = 1.0 is not one of the allowed values +1, -1 (an integer)"),
    (dict(direction=0), "direction = 0 is not one of the allowed values +1, -1 (an integer)"),
    (dict(variations=(0,)), "variations[0] = 0 is outside the allowed range (0, 0.5]"),
    (dict(variations=(0.2, 0.0)), "variations[1] = 0 is outside the allowed range (0, 0.5]"),
    (dict(variations=(0.6,)), "variations[0] = 0.6 is outside the allowed range (0, 0.5]"),
    (dict(variations=()), "variations = () names no speed variation; give at least one in the "
                          "allowed range (0, 0.5]"),
    (dict(variations=0.2), "variations = 0.2 is not a list of speed variations in the allowed "
                           "range (0, 0.5]"),
])
def test_speed_profile_study_refuses_what_the_command_line_refuses(kw, msg, monkeypatch):
    """The library's rule is ``--direction``'s (the integer +1 or -1; argparse's int refuses
    a bool or 1.0) and ``--variations``' (each in (0, 0.5]; k = 0 is the constant-speed row
    the study always has): refused before any simulation."""
    import rodpump.simulator.simulation as simulation
    from rodpump.energy.speed import speed_profile_study

    monkeypatch.setattr(simulation, "simulate", lambda *a, **k: pytest.fail("simulated"))
    with pytest.raises(ParameterError) as e:
        speed_profile_study(load_preset("seed-default"), **kw)
    assert str(e.value) == msg


@pytest.mark.slow
def test_counterbalance_leaves_a_balanced_unit_alone():
    """deep-tapered is balanced (equal up / down torque peaks): the least-energy radius
    saves a few hundredths of a per cent and raises the peak gearbox torque, so the advice
    is to leave the counterweight where it is."""
    p = load_preset("deep-tapered")
    st = counterbalance(p, radii=[1.40, 1.46, 1.49, 1.55, 1.62])
    assert not st.worth_moving
    assert st.recommended is st.current
    assert st.saving_percent == 0.0
    assert st.recommendation().startswith("leave the counterweight at 1.520 m")
    assert st.best.peak_torque_Nm <= st.current.peak_torque_Nm * 1.0001


@pytest.mark.slow
def test_counterbalance_guard_keeps_the_peak_torque_within_the_limit():
    """With the Table 9 transmission losses seed-default's energy optimum moves to about
    1.07 m, where the peak gearbox torque exceeds today's: the guard recommends the best
    radius within today's peak and says why."""
    p = load_preset("seed-default")
    p = replace(p, transmission=replace(p.transmission, efficiency_model="table9"))
    st = counterbalance(p, radii=[1.0, 1.1, 1.2, 1.3, 1.4])
    assert st.optimum_radius_m["energy"] < 1.12
    assert st.recommended.peak_torque_Nm <= st.current.peak_torque_Nm * 1.0001
    assert st.worth_moving and st.saving_percent >= 1.0
    assert any("above the limit" in n for n in st.notes)
    # a given rating above the optimum's peak lets it through
    st2 = counterbalance(p, radii=[1.0, 1.1, 1.2, 1.3, 1.4], gearbox_rating_Nm=60e3)
    assert st2.recommended.radius_m == pytest.approx(st.optimum_radius_m["energy"], abs=1e-6)
