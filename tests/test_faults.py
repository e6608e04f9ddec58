"""The physical parameters that faulty working states change are live in the model:
each one moves the card and production the way the physics says (Chapter 2 states)."""

import numpy as np
import pytest

from rodpump.config import apply_overrides, params_from_dict, preset_dict
from rodpump.simulator import kernel as K
from rodpump.simulator.reservoir import ReservoirParams, inflow_rate
from rodpump.simulator.simulation import simulate


def run(*sets, cycles=5):
    p = params_from_dict(apply_overrides(preset_dict("seed-default"), list(sets)))
    r = simulate(p, cycles=cycles)
    for n in ("polished_rod_load_N", "motor_active_power_W", "plunger_position_m"):
        assert np.all(np.isfinite(r.timeseries[n]))
    return r


@pytest.fixture(scope="module")
def normal():
    return run()


def _upstroke_loads(r):
    """Mean plunger load over the plunger's upstroke and mean polished-rod load over the
    polished rod's upstroke [N]."""
    c = r.last_cycle
    up_p = np.gradient(c["plunger_position_m"], c["t_s"]) > 0
    up_r = np.gradient(c["polished_rod_position_m"], c["t_s"]) > 0
    return c["plunger_load_N"][up_p].mean(), c["polished_rod_load_N"][up_r].mean()


def test_travelling_valve_leak_reduces_production_and_upstroke_load(normal):
    """A leaking travelling valve lets tubing liquid back into the chamber on the upstroke:
    the chamber pressure rises towards the discharge pressure, so the fluid load the plunger
    lifts falls, and more the larger the leak; the rods carry the change to the surface."""
    small = run("pump.tv_leak_conductance_m3sPa=2e-11")
    r = run("pump.tv_leak_conductance_m3sPa=8e-11")
    assert r.summary.volume_per_cycle_m3 < small.summary.volume_per_cycle_m3 \
        < normal.summary.volume_per_cycle_m3
    assert r.summary.volume_per_cycle_m3 < 0.85 * normal.summary.volume_per_cycle_m3
    (pump0, rod0), (pump1, rod1), (pump2, rod2) = map(_upstroke_loads, (normal, small, r))
    assert pump2 < pump1 < pump0 and pump2 < 0.9 * pump0
    # the polished rod's upstroke load falls by at least half the plunger's fall (the rest
    # is spread by the rods' stretch and damping over the stroke), nor by much more
    assert rod2 < rod1 < rod0
    assert 0.5 * (pump0 - pump2) < rod0 - rod2 < 1.5 * (pump0 - pump2)


def test_standing_valve_leak_reduces_production(normal):
    r = run("pump.sv_leak_conductance_m3sPa=8e-11")
    assert r.summary.volume_per_cycle_m3 < 0.9 * normal.summary.volume_per_cycle_m3


def test_rod_break_unloads_the_polished_rod_and_stops_production(normal):
    r = run("rods.break_depth_m=400")
    s = r.summary
    assert s.volume_per_cycle_m3 == pytest.approx(0.0, abs=1e-9)
    # only ~400 m of 7/8 in rod hangs on the polished rod
    assert s.pprl_N < 0.4 * normal.summary.pprl_N
    assert s.mprl_N > 0


def test_tubing_leak_loses_surface_production(normal):
    r = run("reservoir.tubing_leak_area_m2=1e-6", "reservoir.tubing_leak_depth_m=600.0")
    assert 0 < r.summary.volume_per_cycle_m3 < 0.9 * normal.summary.volume_per_cycle_m3
    # a hole that loses more than the pump delivers drains the tubing: the level falls
    # (no error), nothing reaches the wellhead, and the tubing volume balance closes
    r = run("reservoir.tubing_leak_area_m2=1e-5", "reservoir.tubing_leak_depth_m=600.0", cycles=4)
    c = r.last_cycle
    z = c["tubing_level_depth_m"]
    assert r.summary.volume_per_cycle_m3 == pytest.approx(0.0, abs=1e-9)
    assert z[-1] > z[0] > 0.0 and z[-1] < 600.0
    rho = r.params.fluid.density_kgm3
    # (plus the laminar friction of the column the rising plunger lifts, R v_pl)
    from rodpump.simulator.pump import tubing_friction_coefficient
    q = r.params
    R = tubing_friction_coefficient(q.rods.tapers, q.wellbore.tubing_inner_diameter_m,
                                    q.fluid.viscosity_Pas, q.pump.plunger_area_m2)
    fric = R * np.maximum(c["plunger_velocity_m_s"], 0.0)
    np.testing.assert_allclose(c["discharge_pressure_Pa"],
                               q.discharge_pressure_Pa - rho * 9.80665 * z + fric, rtol=1e-12)
    # the hole's orifice law at the recorded level: rho/2 (Q/A)^2 = tubing - annulus pressure
    from rodpump.simulator.reservoir import tubing_leak_flow
    from rodpump.simulator.well import build_model

    M, _ = build_model(r.params)
    D, h = r.params.wellbore.pump_depth_m, c["submergence_m"][-1]
    dp = (r.params.wellbore.wellhead_pressure_Pa + rho * 9.80665 * (600.0 - z[-1])
          - r.params.reservoir.casing_pressure_Pa - rho * 9.80665 * max(600.0 - (D - h), 0.0))
    assert tubing_leak_flow(h, r.params.wellbore.wellhead_pressure_Pa, M.res, z[-1]) == \
        pytest.approx(1e-5 * np.sqrt(2 * dp / rho), rel=1e-9)


def test_plunger_hitting_bottom_and_top(normal):
    rb = run("pump.bottom_spacing_m=0.0")
    assert rb.final_state[K.E_CONTACT] > 0.0  # the stop did work: the plunger hit the cage
    assert rb.summary.plunger_stroke_m < normal.summary.plunger_stroke_m
    rt = run("pump.top_spacing_m=0.0")
    assert rt.final_state[K.E_CONTACT] > 0.0  # ... or the top of the barrel
    # the stop cuts the plunger travel and jolts the rods (the card changes)
    assert rt.summary.plunger_stroke_m < normal.summary.plunger_stroke_m - 0.01
    g = np.linspace(0, 2 * np.pi, 360, endpoint=False)
    def card(r):  # noqa: E306
        c = r.last_cycle
        return np.interp(g, c["phi_rad"] - c["phi_rad"][0], c["polished_rod_load_N"])
    assert np.sqrt(np.mean((card(rt) - card(normal)) ** 2)) > 0.01 * np.ptp(card(normal))


def test_viscosity_and_friction_raise_energy(normal):
    r = run("rods.coulomb_friction_N=3000", "rods.plunger_friction_N=1000")
    assert r.summary.energy_per_cycle_J > normal.summary.energy_per_cycle_J
    assert r.summary.pprl_N > normal.summary.pprl_N
    assert r.summary.mprl_N < normal.summary.mprl_N
    rv = run("fluid.viscosity_Pas=0.0005")  # thin fluid leaks more past the plunger
    assert rv.summary.volume_per_cycle_m3 < normal.summary.volume_per_cycle_m3


def test_vogel_ipr_matches_eq_1_27_and_runs():
    rp = ReservoirParams(ipr="vogel", reservoir_pressure_Pa=8e6, vogel_qmax_m3s=6e-4).to_nt(
        950.0, 0.073, 1140.0)
    for x in (0.0, 0.3, 0.7, 1.0):
        assert inflow_rate(x * 8e6, rp) == pytest.approx(6e-4 * (1 - 0.2 * x - 0.8 * x * x))
    r = run("reservoir.ipr='vogel'", "reservoir.reservoir_pressure_Pa=8e6",
            "reservoir.vogel_qmax_m3s=6e-4", cycles=None)
    assert r.converged


def _one(args):
    p = params_from_dict(apply_overrides(preset_dict("seed-default"), args))
    r = simulate(p, cycles=2)
    return (r.summary.pprl_N, float(r.last_cycle["plunger_load_N"].max()),
            r.summary.intake_pressure_Pa)


def test_runs_in_worker_processes():
    """Parameters are data: many parameter sets through the same compiled kernel in a pool."""
    import concurrent.futures as cf
    import multiprocessing as mp

    sets = [["pump.plunger_diameter_m=0.044"], ["pump.plunger_diameter_m=0.057"]]
    with cf.ProcessPoolExecutor(2, mp_context=mp.get_context("spawn")) as ex:
        res = list(ex.map(_one, sets))
    assert res[0][0] < res[1][0]
    # a larger plunger carries a larger fluid load: the peak plunger load is
    # A_pl (P_d - P_in) (hand calculation; the suction valve's loss adds a little)
    for a, (_, F_max, P_in) in zip(sets, res, strict=True):
        q = params_from_dict(apply_overrides(preset_dict("seed-default"), a))
        assert F_max == pytest.approx(q.pump.plunger_area_m2 * (q.discharge_pressure_Pa - P_in),
                                      rel=0.03)
    # and a worker's result is the in-process result of the same parameters
    assert res[1] == pytest.approx(_one(sets[1]), rel=1e-12)
