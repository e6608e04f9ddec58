"""Bench emulation (Chapter 4): control laws against their closed forms, the bench against
the integrated simulator, the card from motor measurements, the real-time runner and the
network adapter with misbehaving peers.  No timing is asserted."""

import dataclasses
import json
import math
import subprocess
import sys

import numpy as np
import pytest

import rodpump
from rodpump.emulation import core as C
from rodpump.emulation.adapters import SimBench, SimBenchAdapter, UdpAdapter, UdpBenchPeer
from rodpump.emulation.controller import EmulationController, References
from rodpump.emulation.emulate import emulate_bench, state_params
from rodpump.emulation.machines import BenchParams, machine_4ama80b4
from rodpump.emulation.runner import run_loop
from rodpump.errors import ParameterError
from rodpump.simulator.motor import rated_point

IDEAL = dict(drive_torque_bandwidth_Hz=math.inf, load_torque_bandwidth_Hz=math.inf,
             machine_model="lag")


@pytest.fixture(scope="module")
def well():
    p = state_params("normal")
    return p, rodpump.simulate(p)


# ---- machines and laws: closed forms --------------------------------------------------

def test_bench_machine_matches_catalogue_data():
    r = rated_point(machine_4ama80b4())
    assert r.shaft_power_W == pytest.approx(1500.0, rel=1e-6)
    assert r.efficiency == pytest.approx(0.77, abs=0.01)   # seed: efficiency 77 %
    assert 0.04 < r.slip < 0.09
    assert r.shaft_torque_Nm == pytest.approx(1500.0 / r.rotor_speed_rad_s, rel=1e-9)


def test_proposed_law_closed_forms():
    """Eq. (4.21): with J_hat = J_em / f_c the load machine carries M_s / f_c; with J_hat = 0
    it cancels the drive torque (the bench shaft sees nothing); the bench acceleration it
    produces is J_hat/J times the desired one (4.19)."""
    f_c, J_em, Mm, Ms, w = 19.0, 0.6, 8.0, 140.0, 150.0
    Me = C.load_torque_reference(C.PROPOSED, w, Mm, Ms, J_em, 0, 0, 0, 0, J_em / f_c, 0.0, f_c, 0)
    assert Me == pytest.approx(Ms / f_c)
    Me0 = C.load_torque_reference(C.PROPOSED, w, Mm, Ms, J_em, 0, 0, 0, 0, 0.0, 0.0, f_c, 0)
    assert Me0 == pytest.approx(Mm)
    J = 0.0072
    for J_hat in (0.8 * J, J, 1.3 * J):
        Me = C.load_torque_reference(C.PROPOSED, w, Mm, Ms, J_em, 0, 0, 0, 0, J_hat, 0.0, f_c, 0)
        a_bench = (Mm - Me) / J
        a_em = (f_c * Mm - Ms) / J_em
        assert a_bench == pytest.approx(J_hat / J * a_em, rel=1e-12)


def test_other_laws_closed_forms():
    f_c, J_em, Mm, Ms, w = 19.0, 0.6, 8.0, 140.0, 150.0
    # inverse dynamics (4.6): zero acceleration -> the scaled static load minus friction
    Me = C.load_torque_reference(C.INVERSE, w, Mm, Ms, J_em, 0, 0, 0.0, 0, 0.007, 1e-3, f_c, 0)
    assert Me == pytest.approx(Ms / f_c - 1e-3 * w)
    # (4.16) on the desired trajectory (w_m = w_em): M_e = M_m - (J_hat a_em + fv_hat w_em)
    Me = C.load_torque_reference(C.DISTURBANCE, w, Mm, Ms, J_em, w, 2.0, 0, 0, 0.007, 1e-3,
                                 f_c, 0.5)
    assert Me == pytest.approx(Mm - 0.007 * 2.0 - 1e-3 * w)
    # a faster shaft than desired gets more braking, h (w_m - w_em) of (4.15)
    Me2 = C.load_torque_reference(C.DISTURBANCE, w + 1, Mm, Ms, J_em, w, 2.0, 0, 0, 0.007,
                                  1e-3, f_c, 0.5)
    assert Me2 - Me == pytest.approx(0.5)


def test_bench_plant_closed_forms():
    bp = np.zeros(C.N_BP)
    bp[C.BP_J], bp[C.BP_FV] = 0.01, 0.002
    bp[C.BP_MMAX_D] = bp[C.BP_MMAX_L] = 100.0
    # ideal loops, constant torque: w(t) = tau/fv + (w0 - tau/fv) exp(-fv t / J)
    x = np.array([100.0, 0.0, 0.0, 0.0, 0.0])
    C.bench_advance(x, 1.0, 0.5, 0.0, False, bp, 2.0, 1e-3)
    w_inf = 0.5 / 0.002
    assert x[C.X_W] == pytest.approx(w_inf + (100 - w_inf) * math.exp(-0.002 * 2 / 0.01), rel=1e-9)
    # first-order torque loop: 1 - 1/e of a step after one time constant
    bp[C.BP_TD] = 0.01
    x = np.array([0.0, 0.0, 0.0, 0.0, 0.0])
    C.bench_advance(x, 2.0, 0.0, 0.0, False, bp, 0.01, 1e-4)
    assert x[C.X_MM] == pytest.approx(2.0 * (1 - math.exp(-1)), rel=1e-9)
    # torque limit
    x = np.zeros(5)
    bp[C.BP_TD] = 0.0
    C.bench_advance(x, 1e6, 0.0, 0.0, False, bp, 0.01, 1e-4)
    assert x[C.X_MM] == pytest.approx(100.0)


def test_bench_params_reject_bad_input():
    with pytest.raises(ParameterError, match="bench.load_torque_bandwidth_Hz = 0 .*range"):
        BenchParams(load_torque_bandwidth_Hz=0.0)
    with pytest.raises(ParameterError, match="bench.strategy"):
        BenchParams(strategy="magic")
    with pytest.raises(ParameterError, match="bench.dt_fast_s"):
        BenchParams(dt_slow_s=1e-3, dt_fast_s=2e-3)
    with pytest.raises(ParameterError, match="bench.J_hat_factor"):
        BenchParams(J_hat_factor=float("nan"))


# ---- the bench against the integrated simulator ------------------------------------------

def _speed_error(p, sim, b, duration=None):
    r = emulate_bench(p, b, start=sim, duration_s=duration)
    return r


def test_ideal_bench_reproduces_the_simulated_well(well):
    """Ideal torque loops, exact parameters: the bench shaft speed equals the integrated
    simulator's motor speed (a different integration of the same well: full coupled RK4);
    the difference is the sample-and-hold of the slow step and shrinks with it."""
    p, sim = well
    e = {}
    for dts in (0.01, 0.002):
        r = emulate_bench(p, BenchParams(dt_slow_s=dts, **IDEAL), start=sim, duration_s=4.0)
        e[dts] = r.metrics["speed_rms_error_rad_s"]
        swing = r.metrics["speed_ptp_sim_rad_s"]
    assert swing > 1.0                       # the speed really varies over the stroke
    assert e[0.002] < 2e-3 * swing
    assert e[0.002] < 0.5 * e[0.01]          # converges with the slow step


def test_inertia_misestimate_scales_speed_as_eq_4_24(well):
    """With J_hat != J the bench speed changes J_hat/J times as much as the desired (4.19):
    w_m - w_m0 = (J_hat/J)(w_em - w_em0), Eq. (4.24), exactly for ideal loops and no friction."""
    p, sim = well
    m0 = dataclasses.replace(machine_4ama80b4(), B_friction_Nms=0.0)
    for k in (0.8, 1.25):
        b = BenchParams(drive_machine=m0, load_machine=m0, J_hat_factor=k, **IDEAL)
        r = emulate_bench(p, b, start=sim, duration_s=3.0)
        rec = r.records
        dw = rec["w_meas_rad_s"] - rec["w_meas_rad_s"][0]
        dwe = rec["w_em_rad_s"] - rec["w_em_rad_s"][0]
        assert np.ptp(dwe) > 0.5
        assert np.max(np.abs(dw - k * dwe)) < 1e-8 * np.ptp(dwe) + 1e-9
        # and the speed error against the desired speed is (k - 1) times its swing
        err = rec["w_meas_rad_s"] - rec["w_em_rad_s"]
        assert np.ptp(err) == pytest.approx(abs(k - 1) * np.ptp(dwe), rel=0.05)


def test_torque_loop_bandwidth_limits_tracking_eq_4_25(well):
    """(4.25): the tracking error grows as the torque loops get slower - with the reduced
    (lag) model from ideal loops down, and with the electrical (dq) machines."""
    p, sim = well

    def err(bw, model):
        b = BenchParams(drive_torque_bandwidth_Hz=bw, load_torque_bandwidth_Hz=bw,
                        machine_model=model)
        return emulate_bench(p, b, start=sim, duration_s=3.0).metrics[
            "speed_rms_error_vs_model_rad_s"]

    e = [err(bw, "lag") for bw in (math.inf, 200.0, 20.0)]
    assert e[0] < e[1] < e[2]
    assert e[2] > 10 * e[1]
    assert err(20.0, "dq") > 5 * err(200.0, "dq")


# ---- the electrical bench machines (motor model + vector control) ------------------------

def _dq_bench(**kw):
    b = BenchParams(**kw)
    return b, SimBench(b, np.array([150.0, 0.0, 5.0, 4.0, 0.0]))


def test_dq_machines_reduce_to_the_first_order_loop():
    """Decoupled current control makes di_sq/dt = 2 pi f_bw (i_sq_ref - i_sq): without iron
    loss and without the torque trim the dq machine's torque step response is the lag
    model's 1 - exp(-t/T) (the documented reduced model), to integration accuracy."""
    m = dataclasses.replace(machine_4ama80b4(), R_fe_ohm=math.inf)
    for bw in (50.0, 200.0):
        b, sb = _dq_bench(drive_machine=m, load_machine=m, torque_trim=False,
                          drive_torque_bandwidth_Hz=bw, load_torque_bandwidth_Hz=bw)
        assert sb.x[C.X_MM] == pytest.approx(5.0, rel=1e-9)   # starts in steady state
        sb.refs = References(0, 0.0, 8.0, 4.0)
        T = 1.0 / (2 * math.pi * bw)
        t, Mm = [], []
        for _ in range(40):
            sb.advance(T / 10)
            t.append(sb.t)
            Mm.append(sb.x[C.X_MM])
        lag = 5.0 + 3.0 * (1.0 - np.exp(-np.array(t) / T))
        assert np.max(np.abs(np.array(Mm) - lag)) < 0.01 * 3.0


def test_dq_machines_iron_loss_trim_and_bandwidth():
    """With iron loss, rotor-flux current control leaves a torque deficit of P_fe / w (the
    iron-loss drag); the converter's torque trim removes it in steady state.  A sinusoidal
    torque reference at the loop bandwidth comes out at about -3 dB (|G| = 0.707)."""
    b, sb = _dq_bench(torque_trim=False)
    sb.refs = References(0, 0.0, 5.0, 4.0)
    # hold the shaft speed: a huge inertia
    sb.bp[C.BP_J] = 1e6
    sb.advance(0.2)
    e = sb.e
    w = sb.x[C.X_W]
    mp = b.drive_machine.to_nt()
    from rodpump.simulator.motor import iron_current
    i = sb.x[C.X_ED:C.X_ED + 4]
    i_fd, i_fq = iron_current(*i, w, mp)
    P_fe = 1.5 * (i_fd ** 2 + i_fq ** 2) / mp.G_fe
    assert 5.0 - sb.x[C.X_MM] == pytest.approx(P_fe / w, rel=0.1)
    # conservation of energy in steady state: electrical input = mechanical + losses
    from rodpump.simulator.motor import motor_loss
    assert e[C.E_PD] == pytest.approx(sb.x[C.X_MM] * w + motor_loss(*i, w, mp), rel=1e-3)
    b, sb = _dq_bench()
    sb.bp[C.BP_J] = 1e6
    sb.refs = References(0, 0.0, 5.0, 4.0)
    sb.advance(0.3)
    assert sb.x[C.X_MM] == pytest.approx(5.0, abs=0.01)
    bw = b.drive_torque_bandwidth_Hz
    dt = 1.0 / (bw * 40)
    t, Mm = [], []
    for _ in range(400):
        sb.refs = References(0, 0.0, 5.0 + math.sin(2 * math.pi * bw * sb.t), 4.0)
        sb.advance(dt)
        t.append(sb.t)
        Mm.append(sb.x[C.X_MM])
    t, Mm = np.array(t[200:]), np.array(Mm[200:]) - 5.0
    A = np.column_stack([np.sin(2 * math.pi * bw * t), np.cos(2 * math.pi * bw * t)])
    gain = np.hypot(*np.linalg.lstsq(A, Mm, rcond=None)[0])
    assert gain == pytest.approx(1 / math.sqrt(2), abs=0.08)


def test_dq_bench_measures_voltages_currents_and_power(well):
    """The emulated well on the dq bench: every measurement is real and finite, the card from
    motor measurements is within 3 %, and the drive machine's input power exceeds its shaft
    power by its losses whenever it motors."""
    p, sim = well
    r = emulate_bench(p, BenchParams(), start=sim, duration_s=3.0)
    rec = r.records
    for k in ("u_drive_rms_V", "i_drive_rms_A", "p_drive_W", "u_load_rms_V", "i_load_rms_A",
              "p_load_W", "tau_drive_meas_Nm", "tau_load_meas_Nm", "w_meas_rad_s"):
        assert np.all(np.isfinite(rec[k])), k
    assert np.all(rec["u_drive_rms_V"] <= 380 / math.sqrt(3) + 1e-6)
    P_shaft = rec["tau_drive_meas_Nm"] * rec["w_meas_rad_s"]
    mot = P_shaft > 200.0
    assert np.all(rec["p_drive_W"][mot] > P_shaft[mot])
    eta = P_shaft[mot] / rec["p_drive_W"][mot]
    assert 0.5 < np.median(eta) < 0.95
    assert r.metrics["card_rms_error_percent"] < 3.0


def test_card_from_motor_measurements_normal_within_3_percent(well):
    """Eqs. (4.26)-(4.30) on the bench's drive torque and encoder with 200 Hz torque loops:
    within 3 % RMS of the load range of the simulator's true card."""
    p, sim = well
    r = emulate_bench(p, BenchParams(), start=sim)
    m = r.metrics
    assert m["card_rms_error_percent"] < 3.0
    assert m["card_samples_used_fraction"] > 0.85
    # PHIL (4.31)-(4.33) gives the same card from the simulated motor's power balance
    assert m["card_phil_rms_error_percent"] < 3.0
    # the literal Eq. (4.29) (inertia and losses neglected) is worse than the full balance
    assert m["card_literal_4_29_rms_error_percent"] > m["card_rms_error_percent"]


def test_card_angle_from_encoder_agrees_with_angle_from_speed(well):
    """One copy of (4.26)-(4.30): emulation calls rodpump.diagnosis.surface_card_from_motor
    with the encoder angle.  The same function with the crank angle integrated from the
    speed over one cycle (the field path, no encoder) gives the same card on the bench's
    one-cycle motor record."""
    from rodpump.diagnosis.motor_card import surface_card_from_motor

    p, sim = well
    r = emulate_bench(p, BenchParams(), start=sim)
    rec = r.records
    mc = surface_card_from_motor(rec["t_s"], r.metrics["f_c"] * rec["tau_drive_meas_Nm"],
                                 rec["w_meas_rad_s"], p, method="dynamic",
                                 phi_start_rad=float(rec["phi_rad"][0]))
    v = r.card_motor.valid & mc.valid
    rng = r.metrics["load_range_N"]
    assert np.max(np.abs(mc.position_m - r.card_motor.position_m)) < 0.01
    e = np.sqrt(np.mean((mc.load_N - r.card_motor.load_N)[v] ** 2)) / rng
    assert e < 0.015


def test_speed_controlled_drive_machine(well):
    """Drive converter in speed mode (PI, constant reference, as the seed's ACS580): the
    integral action holds the mean speed at the reference over a cycle, the law uses the
    measured drive torque, and the card from motor measurements still matches (< 3 %)."""
    p, sim = well
    r = emulate_bench(p, BenchParams(drive_mode="speed"), start=sim)
    w = r.records["w_meas_rad_s"]
    w_ref = float(np.mean(sim.last_cycle["motor_speed_rad_s"]))
    assert abs(np.mean(w) - w_ref) < 0.05 * np.ptp(w) + 0.05
    assert r.metrics["card_rms_error_percent"] < 3.0
    assert r.metrics["card_phil_rms_error_percent"] < 3.0   # PHIL: its own hardware loop


def test_phil_hardware_loop_eq_4_31_to_4_33(well):
    """PHIL (Fig. 4.29): the load converter forces the simulated stator current through the
    coupling inductor.  Energy: the power measured on the inductor current (4.31) equals the
    simulated motor's input power over the run (the loop tracks); a slower current loop
    tracks worse; the torque from (4.33) with the iron-loss motor's full loss balance beats
    the printed (4.32) (copper only), and its card matches the bench's (Fig. 4.30)."""
    from rodpump.emulation.phil import PhilParams, simulate_phil

    p, sim = well
    r = simulate_phil(p, sim, 3.0)
    rec = r.records
    P = rec["p_model_W"]
    assert abs(np.mean(rec["p_in_W"] - P)) < 2e-3 * np.mean(np.abs(P))
    slow = simulate_phil(p, sim, 3.0, PhilParams(current_bandwidth_Hz=50.0)).records
    assert np.mean(slow["i_track_rms_A"]) > 5 * np.mean(rec["i_track_rms_A"])
    e_full = np.sqrt(np.mean((rec["tau_phil_Nm"] - rec["tau_motor_Nm"]) ** 2))
    e_cu = np.sqrt(np.mean((rec["tau_phil_copper_Nm"] - rec["tau_motor_Nm"]) ** 2))
    assert e_full < 0.2 * e_cu
    # iron loss is what the printed (4.32) misses: P_loss - P_copper = the iron loss
    assert np.all(rec["p_loss_W"] > rec["p_loss_copper_W"])
    m = emulate_bench(p, BenchParams(), start=sim).metrics
    assert m["card_phil_rms_error_percent"] < m["card_phil_copper_only_rms_error_percent"]
    assert m["card_phil_vs_bench_rms_percent"] < 3.0


def test_speed_observer_against_encoder_noise(well):
    """A 1000 ppr encoder and noisy torque estimates: the bench PC's speed observer brings
    the card from motor measurements back under 3 % (raw encoder speed: worse); with ideal
    measurements the observer changes nothing that matters."""
    p, sim = well
    noisy = dict(encoder_ppr=1000, speed_noise_rad_s=0.05, torque_noise_Nm=0.1)
    raw = emulate_bench(p, BenchParams(speed_observer_Hz=0.0, **noisy), start=sim, phil=False)
    obs = emulate_bench(p, BenchParams(**noisy), start=sim, phil=False)
    assert obs.bench.observer_Hz == pytest.approx(10.0)
    assert obs.metrics["card_rms_error_percent"] < 3.0
    assert obs.metrics["card_rms_error_percent"] < raw.metrics["card_rms_error_percent"]
    assert obs.metrics["speed_rms_error_rad_s"] < raw.metrics["speed_rms_error_rad_s"]
    ideal_off = emulate_bench(p, BenchParams(), start=sim, phil=False).metrics
    ideal_on = emulate_bench(p, BenchParams(speed_observer_Hz=10.0), start=sim,
                             phil=False).metrics
    assert ideal_on["card_rms_error_percent"] == pytest.approx(
        ideal_off["card_rms_error_percent"], abs=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("state", ["gas_interference", "travelling_valve_leak", "hitting_top",
                                   "hitting_bottom"])
def test_card_from_motor_measurements_faulty_states(state):
    p = state_params(state)
    r = emulate_bench(p, BenchParams(), state=state)
    assert r.metrics["card_rms_error_percent"] < 5.0


# ---- real-time runner and adapters ----------------------------------------------------

@pytest.fixture(scope="module")
def controller_factory(well):
    p, sim = well

    def make(**kw):
        return EmulationController(p, BenchParams(**kw), start=sim)
    return make


def test_runner_with_simulated_bench(controller_factory):
    c = controller_factory()
    rep = run_loop(c, SimBenchAdapter(c.bench, c.initial_bench_state()), 0.3, paced=True)
    assert rep.steps == 30 and not rep.fail_safe
    assert len(c.rows) == 30
    assert rep.deadline_misses >= 0 and rep.max_jitter_s >= 0.0


class Recording(UdpAdapter):
    def write(self, refs):
        self.last_written = refs
        super().write(refs)


def _udp_run(controller_factory, misbehave, duration=1.0, stale=20):
    c = controller_factory()
    peer = UdpBenchPeer(c.bench, c.initial_bench_state(), c.bench.dt_slow_s,
                        misbehave=misbehave, after_s=0.3).start()
    ad = Recording(peer.address, stale_steps=stale)
    try:
        rep = run_loop(c, ad, duration, paced=True)
    finally:
        peer.stop()
    return rep, ad, peer


def test_udp_peer_closes_the_loop(controller_factory):
    rep, ad, peer = _udp_run(controller_factory, None, duration=0.5, stale=50)
    assert not rep.fail_safe, rep.faults
    assert peer.answered >= rep.steps - 1
    assert ad.last_written.tau_load_ref != 0.0


@pytest.mark.parametrize("misbehave,reason", [("stall", "stalled"),
                                              ("disconnect", "disconnected"),
                                              ("garbage", "invalid")])
def test_udp_misbehaving_peer_fails_safe(controller_factory, misbehave, reason):
    rep, ad, peer = _udp_run(controller_factory, misbehave)
    assert rep.fail_safe
    assert reason in rep.faults[0]["reason"]
    assert rep.steps == 100                      # the runner kept its schedule to the end
    assert ad.last_written == References.safe()  # torque references zero
    if misbehave == "garbage":                   # the peer still listens: it got the zeros
        assert peer.plant.refs.tau_load_ref == 0.0 and peer.plant.refs.tau_drive_ref == 0.0


# ---- Modbus TCP adapter (pymodbus) against a pymodbus server on loopback -----------------

def _modbus_run(controller_factory, misbehave, duration=1.0, stale=20):
    from rodpump.emulation.modbus import ModbusBenchPeer, ModbusTcpAdapter

    c = controller_factory()
    peer = ModbusBenchPeer(c.bench, c.initial_bench_state(), c.bench.dt_slow_s,
                           misbehave=misbehave, after_s=0.3).start()
    ad = ModbusTcpAdapter(peer.address, stale_steps=stale)
    written = []
    w0 = ad.write
    ad.write = lambda refs: (written.append(refs), w0(refs))[1]
    try:
        rep = run_loop(c, ad, duration, paced=True)
    finally:
        peer.stop()
    return rep, written, peer, c, ad


def test_modbus_register_codec_round_trip():
    from rodpump.emulation import modbus as MB
    from rodpump.emulation.controller import Measurement

    seq, refs = MB.decode_refs(MB.encode_refs(70000, References(1, 155.25, -3.5, 7.125)))
    assert seq == 70000 and refs == References(1, 155.25, -3.5, 7.125)
    m = Measurement(1.5, 150.0, 1e5 + 0.123456789, 5.0, 4.0, 4.5, 150.0, 2.0, 900.0, 120.0,
                    2.1, -500.0)
    s2, status, vals = MB.decode_meas(MB.encode_meas(5, 0, m))
    assert (s2, status) == (5, 0) and tuple(vals) == dataclasses.astuple(m)   # exact


def test_modbus_peer_closes_the_loop(controller_factory):
    rep, written, peer, c, ad = _modbus_run(controller_factory, None, duration=0.5, stale=50)
    assert not rep.fail_safe, rep.faults
    if ad.counters["late"]:  # (as test_network_loop_equals_the_in_process_bench)
        pytest.skip(f"{ad.counters['late']} late answers on this loaded machine")
    assert peer.answered >= rep.steps - 1
    assert written[-1].tau_load_ref != 0.0
    assert np.all(np.isfinite(c.records()["u_drive_rms_V"]))   # electrical bench over Modbus


@pytest.mark.parametrize("misbehave,reason", [("stall", "stalled"),
                                              ("disconnect", "disconnected"),
                                              ("garbage", "invalid")])
def test_modbus_misbehaving_peer_fails_safe(controller_factory, misbehave, reason):
    rep, written, peer, _, _ = _modbus_run(controller_factory, misbehave)
    assert rep.fail_safe
    assert reason in rep.faults[0]["reason"]
    assert rep.steps == 100                      # the runner kept its schedule to the end
    assert written[-1] == References.safe()      # torque references zero
    if misbehave == "garbage":                   # the server still listens: it got the zeros
        assert peer.plant.refs.tau_load_ref == 0.0 and peer.plant.refs.tau_drive_ref == 0.0


@pytest.mark.parametrize("kind", ["udp", "modbus"])
def test_network_loop_equals_the_in_process_bench(controller_factory, kind):
    """The network peers step the same simulated bench once per references and carry exact
    doubles: when no answer is late the records equal the in-process adapter's bit for bit
    (regression: the peers used to advance on the references sent before the loop)."""
    from rodpump.emulation.modbus import ModbusBenchPeer, ModbusTcpAdapter

    c0 = controller_factory()
    run_loop(c0, SimBenchAdapter(c0.bench, c0.initial_bench_state()), 0.5, paced=True)
    c = controller_factory()
    Peer, Adapter = (UdpBenchPeer, UdpAdapter) if kind == "udp" else \
        (ModbusBenchPeer, ModbusTcpAdapter)
    peer = Peer(c.bench, c.initial_bench_state(), c.bench.dt_slow_s).start()
    ad = Adapter(peer.address, stale_steps=50)
    try:
        rep = run_loop(c, ad, 0.5, paced=True)
    finally:
        peer.stop()
    assert not rep.fail_safe, rep.faults
    if ad.counters["late"]:
        pytest.skip(f"{ad.counters['late']} late answers on this loaded machine")
    a, b = c0.records(), c.records()
    for k in ("w_meas_rad_s", "tau_drive_meas_Nm", "tau_load_ref_Nm", "u_drive_rms_V"):
        assert np.array_equal(a[k], b[k]), k


# ---- CLI --------------------------------------------------------------------------------

def _cli(*args):
    return subprocess.run([sys.executable, "-m", "rodpump.cli", *args], capture_output=True,
                          text=True, timeout=600)


def test_cli_emulate_bench_and_realtime(tmp_path):
    r = _cli("emulate", "bench", "--state", "normal", "--duration", "2", "--out",
             str(tmp_path / "b"))
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "b" / "metrics.json").read_text())
    assert m["card_rms_error_percent"] > 0 and m["speed_rms_error_rad_s"] >= 0
    for f in ("speed.png", "torque.png", "power.png", "card.png", "emulation.csv"):
        assert (tmp_path / "b" / f).stat().st_size > 0
    r = _cli("realtime", "--adapter", "sim", "--duration", "0.3", "--out", str(tmp_path / "r"))
    assert r.returncode == 0, r.stderr
    d = json.loads((tmp_path / "r" / "realtime.json").read_text())
    assert d["steps"] == 30
    for k in ("deadline_misses", "max_jitter_s", "duration_s"):
        assert k in d
    assert d["against_simulator"]["model_card_rms_error_percent"] < 1.0


@pytest.mark.parametrize("args,needle", [
    (["emulate", "bench", "--state", "bogus", "--out", "/tmp/x"], "bogus"),
    (["emulate", "bench", "--duration", "-1", "--out", "/tmp/x"], "--duration"),
    (["emulate", "bench", "--bandwidth", "0", "--out", "/tmp/x"], "--bandwidth"),
    (["realtime", "--adapter", "udp", "--duration", "1"], "--peer"),
    (["realtime", "--adapter", "udp", "--peer", "nohost", "--duration", "1"], "--peer"),
    (["realtime", "--adapter", "modbus", "--duration", "1"], "--peer"),
])
def test_cli_bad_input_is_one_line(args, needle, capsys, tmp_path):
    from rodpump.cli import main

    args = [a.replace("/tmp/x", str(tmp_path / "x")) for a in args]  # a folder of its own
    assert main(args) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


# ---- property-based: bad input is refused with a clear error, good input stays finite -----

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10, 10**6))


@settings(max_examples=80, deadline=None)
@given(bw=_floats, jf=_floats, dts=_floats, noise=_floats, ppr=st.one_of(_floats, st.booleans()),
       model=st.sampled_from(["dq", "lag", "DQ", ""]), obs=st.one_of(st.none(), _floats))
def test_bench_params_valid_or_one_line_error(bw, jf, dts, noise, ppr, model, obs):
    try:
        b = BenchParams(load_torque_bandwidth_Hz=bw, J_hat_factor=jf, dt_slow_s=dts,
                        speed_noise_rad_s=noise, encoder_ppr=ppr, machine_model=model,
                        speed_observer_Hz=obs)
    except ParameterError as e:
        msg = str(e)
        assert msg.startswith("bench.") and "\n" not in msg
        return
    assert b.load_torque_bandwidth_Hz == math.inf or 0.1 <= b.load_torque_bandwidth_Hz <= 1e5
    if b.machine_model == "dq":
        assert 5.0 <= b.load_torque_bandwidth_Hz <= 300.0
    assert 0.1 <= b.J_hat_factor <= 10 and 1e-5 <= b.dt_slow_s <= 0.1
    assert b.J_kgm2 > 0
    assert 0.0 <= b.observer_Hz <= 0.2 / b.dt_slow_s and math.isfinite(b.observer_Hz)


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 3), st.lists(st.floats(-1e4, 1e4), min_size=8, max_size=8),
       st.floats(0.01, 100.0), st.floats(1e-4, 1.0), st.floats(1.0, 100.0))
def test_laws_finite_for_finite_input(strategy, v, J_em, J_hat, f_c):
    Me = C.load_torque_reference(strategy, v[0], v[1], v[2], J_em, v[3], v[4], v[5], v[6],
                                 J_hat, abs(v[7]) * 1e-6, f_c, 0.5)
    assert math.isfinite(Me)


def test_stability_verdict_on_synthetic_speeds():
    from rodpump.emulation.emulate import stability_verdict

    t = np.linspace(0.0, 10.0, 1001)
    w_sim = 157.0 + 1.4 * np.sin(2 * np.pi * 0.1 * t)            # 2.8 rad/s swing
    ok, why = stability_verdict(w_sim + 0.05 * np.sin(40 * t), w_sim)
    assert ok and why == ""
    growing = w_sim + 0.5 * np.exp(0.4 * t) * np.sin(2 * np.pi * 1.3 * t)  # to ~27 rad/s
    ok, why = stability_verdict(growing, w_sim)
    assert not ok and "unstable" in why and "rad/s" in why
    ok, why = stability_verdict(np.where(t > 5, np.nan, w_sim), w_sim)
    assert not ok and "non-finite" in why


@pytest.mark.slow
def test_cli_emulate_bench_that_diverges_exits_3(tmp_path):
    # 30 Hz loops and a 20 % inertia misestimate on a well hitting the top: the speed swings
    # by ~28 rad/s about a well that swings 2.8 rad/s (card error 70 %); this said ok, exit 0
    r = _cli("emulate", "bench", "--state", "hitting_top", "--bandwidth", "30",
             "--j-hat-factor", "1.2", "--out", str(tmp_path / "b"), "--quiet")
    assert r.returncode == 3, r.stdout + r.stderr
    assert "unstable" in r.stderr and "Traceback" not in r.stderr
    m = json.loads((tmp_path / "b" / "metrics.json").read_text())
    assert m["ok"] is False and m["stable"] is False and "unstable" in m["problem"]


def test_udp_adapter_names_the_address_it_cannot_bind_or_reach():
    # a socket bound to loopback cannot reach another host: the error said only
    # "Invalid argument"
    from rodpump.emulation.adapters import UdpAdapter
    from rodpump.errors import ParameterError

    with pytest.raises(ParameterError, match=r"192\.0\.2\.10:5005.*cannot be reached from the "
                                             r"local address 127\.0\.0\.1"):
        UdpAdapter(("192.0.2.10", 5005), local=("127.0.0.1", 0)).open()
    with pytest.raises(ParameterError, match=r"cannot bind the local address 192\.0\.2\.99:0"):
        UdpAdapter(("127.0.0.1", 5005), local=("192.0.2.99", 0)).open()
    with pytest.raises(ParameterError, match="cannot be resolved"):
        UdpAdapter(("no-such-host.invalid", 5005)).open()
    a = UdpAdapter(("127.0.0.1", 5005))          # loopback peer: bound to loopback
    a.open()
    assert a.sock.getsockname()[0] == "127.0.0.1"
    a.close()


def test_the_real_time_model_runs_the_kernel_the_simulator_compiled(well):
    """model_slow_step hands the kernel the argument types of the simulator's own call (an
    integer constant there is typed by Numba as a literal and compiles the kernel once
    more, half a minute to a minute): compiled afresh here, it adds no kernel signature.
    (phil_run makes the same call.)"""
    import numba

    from rodpump.simulator import kernel as K

    p, sim = well
    ctrl = EmulationController(p, BenchParams(), start=sim)
    before = set(map(str, K.run.signatures))
    assert before                                   # the simulator's call is compiled
    step = numba.njit(C.model_slow_step.py_func)
    b = ctrl.bench
    out = step(ctrl.y.copy(), ctrl.mode, ctrl.t, ctrl.M, ctrl.w_em, ctrl.phi_start, True,
               b.dt_fast_s, b.dt_slow_s, ctrl._dy, ctrl._aux, ctrl._buf)
    assert out[4] == 1                              # reached the end of the slow step
    assert set(map(str, K.run.signatures)) == before
