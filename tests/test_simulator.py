"""Integrated simulator: physics checks against hand calculations, conservation and a
second solver."""

import math

import numpy as np
import pytest

from rodpump.config import apply_overrides, params_from_dict, preset_dict
from rodpump.simulator import kernel as K
from rodpump.simulator.pump import DISCHARGE, SUCTION
from rodpump.simulator.simulation import TimeSeries, simulate
from rodpump.simulator.well import build_model

G = 9.80665


def seed_with(*sets, preset="seed-default"):
    return params_from_dict(apply_overrides(preset_dict(preset), list(sets)))


def test_seed_default_reaches_periodic_steady_state(seed_result):
    r = seed_result
    assert r.converged
    # independent evidence of periodicity: one more cycle from the final state, integrated
    # here, repeats the last cycle's card (RMS change < the tolerance x load range)
    M, info = build_model(r.params)
    y = r.final_state.copy()
    t0 = float(r.last_cycle["t_s"][-1])
    buf = np.empty((40000, K.N_AUX))
    t, _, rows, _, status = K.run(y, r.final_mode, t0, M, r.dt_s, y[K.PHI] + 2 * math.pi,
                                  t0 + 100.0, 1, buf)
    assert status == 0
    nxt = TimeSeries(buf[:rows])
    grid = np.linspace(0.05, 2 * math.pi - 0.05, 360)
    c = r.last_cycle
    F_last = np.interp(grid, c["phi_rad"] - c["phi_rad"][0], c["polished_rod_load_N"])
    F_next = np.interp(grid, nxt["phi_rad"] - nxt["phi_rad"][0], nxt["polished_rod_load_N"])
    change = np.sqrt(np.mean((F_next - F_last) ** 2)) / np.ptp(F_last)
    assert change < r.params.simulation.card_tolerance
    assert t - t0 == pytest.approx(r.summary.cycle_time_s, rel=1e-3)
    s = r.summary
    # the stroke equals the linkage's stroke (kinematics drive the polished rod)
    assert s.stroke_m == pytest.approx(r.params.geometry.stroke_m, rel=1e-3)
    # SPM from the motor speed and the transmission ratio (slip of a few %)
    spm_sync = 50.0 / 2 * 60.0 / r.params.transmission.overall_ratio
    assert 0.95 * spm_sync < s.spm < 1.02 * spm_sync
    assert 0.0 < s.fillage <= 1.0
    assert s.mprl_N < s.pprl_N
    for name in ("t_s", "polished_rod_load_N", "motor_active_power_W"):
        assert np.all(np.isfinite(r.timeseries[name]))


def test_slow_pumping_limit_loads_are_static_loads():
    """At 0.5 SPM, dynamic and viscous loads vanish: the upstroke load tends to the buoyant
    rod weight plus the fluid load on the plunger plus the dry friction, the downstroke load
    to the buoyant rod weight less the dry friction (hand calculation from the data, within
    2 %)."""
    p = seed_with("transmission.gear_ratio=480", "wellbore.wellhead_pressure_Pa=0",
                  "reservoir.initial_submergence_m=300", "simulation.level_mode='transient'")
    r = simulate(p, cycles=2)
    c = r.last_cycle
    h = c["polished_rod_position_m"]
    v = c["polished_rod_velocity_m_s"]
    F = c["polished_rod_load_N"]
    S = np.ptp(h)
    mid = (h > 0.3 * S) & (h < 0.7 * S)
    up = mid & (v > 0)
    dn = mid & (v < 0)
    rho = p.fluid.density_kgm3
    W_rf = p.rods.buoyant_weight_N(rho) + p.rods.plunger_mass_kg * G * (1 - rho / 7850.0)
    P_in = p.reservoir.casing_pressure_Pa + rho * G * np.mean(c["submergence_m"])
    F_o = p.pump.plunger_area_m2 * (p.discharge_pressure_Pa - P_in)
    # dry friction (stuffing box, plunger, rod-tubing) does not vanish with the speed
    F_f = p.rods.stuffing_box_friction_N + p.rods.plunger_friction_N + p.rods.coulomb_friction_N
    assert np.median(F[up]) == pytest.approx(W_rf + F_o + F_f, rel=0.02)
    assert np.median(F[dn]) == pytest.approx(W_rf - F_f, rel=0.02)
    assert r.summary.spm < 0.7


def test_energy_per_cycle_balances_during_startup():
    """Electrical input = motor copper and friction losses + transmission loss + rod damping
    + work on the pump fluid + change of stored energy (within 1 %), over the first two cycles
    from standstill of the rods, where the stored energy changes a lot."""
    from rodpump.simulator.simulation import energy_balance, initial_state

    p = seed_with("reservoir.initial_submergence_m=50")
    M, info = build_model(p)
    y0 = initial_state(M, info, p, 50.0)
    y = y0.copy()
    buf = np.empty((20000, K.N_AUX))
    t, mode, rows, steps, status = K.run(y, 0, 0.0, M, 1e-3, info.phi0 + 4 * math.pi, 100.0,
                                         10, buf)
    assert status == 0
    eb = energy_balance(M, y0, y)
    assert abs(eb.residual_J) < 0.01 * eb.electrical_input_J
    # the terms are all substantial, so the balance is not trivially satisfied
    assert eb.motor_copper_loss_J > 0.02 * eb.electrical_input_J
    assert eb.transmission_loss_J > 0.02 * eb.electrical_input_J
    assert eb.rod_damping_loss_J > 0.01 * eb.electrical_input_J
    assert eb.pump_work_J > 0.3 * eb.electrical_input_J
    assert abs(eb.stored_energy_change_J) > 100.0


def test_periodic_energy_balance_of_seed(seed_result):
    """The accumulated energy terms against integrals of the recorded outputs (trapezoid rule
    on the output samples, a different path from the RK4 accumulators), and the pump work
    against the area of the pump card."""
    r = seed_result
    eb = r.energy_balance
    c = r.last_cycle
    E_in = np.trapezoid(c["motor_active_power_W"], c["t_s"])
    assert eb.electrical_input_J == pytest.approx(E_in, rel=3e-3)
    # pump work = closed integral of plunger load over plunger travel (card area)
    W_card = np.trapezoid(c["plunger_load_N"] * c["plunger_velocity_m_s"], c["t_s"])
    assert eb.pump_work_J == pytest.approx(W_card, rel=5e-3)
    assert abs(eb.relative_residual) < 2e-3  # tighter than the 1 % simulate() enforces
    # in the periodic state the stored energy returns (to < 1 % of the input)
    assert abs(eb.stored_energy_change_J) < 0.01 * eb.electrical_input_J


def _kernel_vs_reference(r, method="Radau"):
    from rodpump.simulator.reference import outputs, run_reference

    M, _ = build_model(r.params)
    y0 = r.final_state.copy()
    m0 = r.final_mode
    t0 = float(r.last_cycle["t_s"][-1])
    phi_end = y0[K.PHI] + 2 * math.pi
    y = y0.copy()
    buf = np.empty((20000, K.N_AUX))
    out = K.run(y, m0, t0, M, r.dt_s, phi_end, t0 + 100.0, 1, buf)
    assert out[4] == 0
    kern = TimeSeries(buf[:out[2]])
    T, Y, modes, y_ref, _, _ = run_reference(M, y0, m0, t0, phi_end, method=method, rtol=1e-7)
    ref = TimeSeries(outputs(M, T, Y, modes))
    grid = np.linspace(y0[K.PHI] + 0.01, phi_end - 0.01, 720)
    for col in ("polished_rod_load_N", "plunger_load_N", "motor_active_power_W"):
        a = np.interp(grid, kern["phi_rad"], kern[col])
        b = np.interp(grid, ref["phi_rad"], ref[col])
        assert np.sqrt(np.mean((a - b) ** 2)) < 0.005 * np.ptp(b), col
    assert y[K.E_IN] - y0[K.E_IN] == pytest.approx(y_ref[K.E_IN] - y0[K.E_IN], rel=2e-3)


@pytest.mark.slow
def test_fixed_step_kernel_agrees_with_scipy_radau(seed_result):
    """Same equations, independent integrator: card RMS difference < 0.5 % of the load range
    (normal state: liquid-filled chamber, the stiff hydraulic-spring case)."""
    _kernel_vs_reference(seed_result)


@pytest.mark.slow
@pytest.mark.parametrize("sets", [
    ["pump.free_gas_fraction=0.03"],                                       # a little gas
    ["reservoir.productivity_index_m3sPa=2e-11"],                          # pumped off
    ["pump.tv_leak_conductance_m3sPa=8e-11", "pump.bottom_spacing_m=0"],   # leak + hitting
])
def test_kernel_agrees_with_scipy_in_faulty_states(sets):
    r = simulate(seed_with(*sets), cycles=4)
    _kernel_vs_reference(r, method="BDF")


def test_low_inflow_gives_incomplete_fillage_and_falling_level():
    # transient: the level falls from 60 m while inflow is below the pump displacement
    p = seed_with("reservoir.productivity_index_m3sPa=2e-11",
                  "reservoir.initial_submergence_m=60", "simulation.level_mode='transient'")
    r = simulate(p, cycles=4)
    subs = [c.submergence_start_m for c in r.cycles]
    assert all(b < a for a, b in zip(subs, subs[1:], strict=False))
    # pumped-off equilibrium: incomplete fillage.  Low casing pressure, so that the annulus
    # gas the pump draws is compressed ~50:1 before the travelling valve opens and the
    # TV-open plunger travel displaces (almost) only liquid.
    # (the 2-1/4 in pump of seed-overbalanced: with seed-default's 83 mm pump this PI pumps
    # off so far that the equilibrium level takes more than max_cycles to settle)
    p2 = seed_with("reservoir.productivity_index_m3sPa=2e-11", "reservoir.casing_pressure_Pa=1e5",
                   preset="seed-overbalanced")
    r2 = simulate(p2)
    s = r2.summary
    assert s.fillage < 0.8
    assert s.submergence_m < 2.0
    # produced volume (flow integrals) = what the TV-open plunger travel of the card pushes
    # out (A x stroke x fillage), less the share of compressed gas in the chamber while the
    # travelling valve is open, less the liquid's compression from intake to discharge
    # pressure (hand calculation; slippage ~0.7 % is left in the tolerance)
    c = r2.last_cycle
    d = c["valve_mode"] == DISCHARGE
    gas_share = float(np.mean(c["gas_volume_m3"][d] / c["chamber_volume_m3"][d]))
    assert 0.01 < gas_share < 0.2  # the gas term matters here
    dP = p2.discharge_pressure_Pa - s.intake_pressure_Pa
    # (the TV-open travel: the summary's fillage adds the liquid-compression travel that the
    # last factor accounts for here)
    V_card = p2.pump.plunger_area_m2 * s.plunger_stroke_m * s.fillage_tv_open
    V_hand = V_card * (1 - gas_share) * (1 - dP / p2.pump.liquid_bulk_modulus_Pa)
    assert s.volume_per_cycle_m3 == pytest.approx(V_hand, rel=0.012)
    # and in the periodic state the pump takes what the reservoir gives
    q_res_mean = np.trapezoid(c["inflow_rate_m3_s"], c["t_s"]) / np.ptp(c["t_s"])
    assert s.volume_per_cycle_m3 / s.cycle_time_s == pytest.approx(q_res_mean, rel=0.03)


def test_full_pump_volume_matches_card(seed_result):
    s = seed_result.summary
    p = seed_result.params
    assert s.fillage > 0.95
    V_card = p.pump.plunger_area_m2 * s.plunger_stroke_m * s.fillage
    assert s.volume_per_cycle_m3 == pytest.approx(V_card, rel=0.03)


def test_valve_sequence_of_normal_state(seed_result):
    """Table 3: the standing valve is open (pumping phase) only while the plunger rises and for
    most of its upward travel; the travelling valve (discharging phase) only while it falls and
    for most of its downward travel."""
    c = seed_result.last_cycle
    m = c["valve_mode"][:-1]
    dx = np.diff(c["plunger_position_m"])
    assert np.all(dx[m == SUCTION] > -1e-4)
    assert np.all(dx[m == DISCHARGE] < 1e-4)
    up = dx > 0
    dn = dx < 0
    assert np.sum(dx[up & (m == SUCTION)]) > 0.8 * np.sum(dx[up])
    assert np.sum(-dx[dn & (m == DISCHARGE)]) > 0.8 * np.sum(-dx[dn])


def test_gas_reduces_fillage_and_production(seed_result):
    p = seed_with("pump.free_gas_fraction=0.3")
    r = simulate(p, cycles=6)
    assert r.summary.fillage < seed_result.summary.fillage - 0.1
    assert r.summary.volume_per_cycle_m3 < seed_result.summary.volume_per_cycle_m3


@pytest.mark.parametrize("name", ["shallow-light", "deep-tapered", "seed-overbalanced"])
def test_other_presets_converge_with_closed_energy_balance(name):
    from rodpump.config import load_preset

    r = simulate(load_preset(name))
    assert r.converged
    assert abs(r.energy_balance.relative_residual) < 1e-3
    assert r.summary.fillage > 0.9
    assert r.summary.stroke_m == pytest.approx(r.params.geometry.stroke_m, rel=1e-3)


def test_an_integer_parameter_runs_the_kernel_compiled_for_floats():
    """build_model's tuples are all-float: a parameter written as an integer (``1155`` in a
    file or a ``--set``) gives the model types of the same number written as a float, so
    the kernel already compiled runs it (no second compilation) with the same result."""
    import numba

    as_float = seed_with("wellbore.pump_depth_m=1155.0", "pump.free_gas_fraction=0.0",
                         "reservoir.tubing_leak_depth_m=600.0")
    as_int = seed_with("wellbore.pump_depth_m=1155", "pump.free_gas_fraction=0",
                       "reservoir.tubing_leak_depth_m=600")
    assert type(as_int.wellbore.pump_depth_m) is int  # the integer reaches the parameters
    assert numba.typeof(build_model(as_int)[0]) == numba.typeof(build_model(as_float)[0])
    a = simulate(as_float, cycles=1)
    n = len(K.run.signatures)
    b = simulate(as_int, cycles=1)
    assert len(K.run.signatures) == n
    assert b.summary == a.summary and np.array_equal(b.final_state, a.final_state)
