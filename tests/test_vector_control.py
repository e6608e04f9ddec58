"""Rotor-flux-oriented vector control as a supply of the kernel (Eq. (3.45))."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from rodpump.energy import optimize_flux, vector_drive
from rodpump.errors import ParameterError
from rodpump.simulator.motor import motor_rhs, seed_motor_params
from rodpump.simulator.simulation import simulate
from rodpump.simulator.supply import GridSupply, flux_schedule_value, vector_control


@pytest.fixture(scope="module")
def vec_result(seed_params):
    return simulate(vector_drive(seed_params))


def test_vector_control_holds_the_speed_reference(vec_result, seed_params):
    r = vec_result
    assert r.converged and abs(r.energy_balance.relative_residual) < 1e-6
    w = r.last_cycle["motor_speed_rad_s"]
    t = r.last_cycle["t_s"]
    u_r = seed_params.transmission.to_nt().u_r
    w_ref = seed_params.supply.frequency_Hz / seed_params.motor.pole_pairs * 2 * np.pi
    # speed PI: no steady error in the cycle mean (integral action)
    assert np.trapezoid(w, t) / np.ptp(t) == pytest.approx(w_ref, rel=5e-4)
    assert r.summary.spm == pytest.approx(w_ref / (2 * np.pi) * 60 / u_r, rel=2e-3)
    # speed ripple under the pumping load (1 Hz speed loop): a few percent
    ripple = np.ptp(w) / np.mean(w)
    assert ripple < 0.12
    # a slower speed loop lets the speed swing more with the cyclic load
    q = vector_drive(seed_params)
    q = replace(q, supply=replace(q.supply, speed_bandwidth_Hz=0.5))
    w05 = simulate(q).last_cycle["motor_speed_rad_s"]
    assert np.ptp(w05) / np.mean(w05) > 1.5 * ripple


def test_rated_flux_energy_agrees_with_the_kernel_run(vec_result):
    """The flux optimiser's exact flux-oriented model at rated flux, fed with the vector run's
    torque and speed, gives that run's electrical energy (the kernel integrates the full
    dq model with the controllers)."""
    o = optimize_flux(vec_result.params, result=vec_result)
    assert o.rated.energy_J == pytest.approx(vec_result.summary.energy_per_cycle_J, rel=0.01)
    assert o.optimal.energy_J < o.seed.energy_J < o.rated.energy_J


# ---------------------------------------------------------------------------------------
# speed loop: step responses against the closed form (second solver: SciPy LSODA on the
# same motor and controller functions with a constant inertia)


J_TEST = 0.6  # rotor-side inertia [kg m^2]


def _drive(sp, p, T_L, y0, t_end):
    def f(t, y):
        i_sd, i_sq, i_md, i_mq, w, phi, xw, xf = y
        u_d, u_q, w_s, dxw, dxf = vector_control(t, phi, w, i_sd, i_sq, i_md, i_mq, xw, xf,
                                                 sp, p)
        d = motor_rhs(i_sd, i_sq, i_md, i_mq, w, u_d, u_q, w_s, p)
        return [d[0], d[1], d[2], d[3], (d[4] - T_L) / J_TEST, w, dxw, dxf]

    return solve_ivp(f, (0.0, t_end), y0, method="LSODA", rtol=1e-8, atol=1e-8,
                     max_step=2e-3, dense_output=True)


def _settled(sp, p, w0):
    s = _drive(sp, p, 0.0, [sp.i_md_ref, 0, sp.i_md_ref, 0, w0, 0, 0, 0], 3.0)
    return s.y[:, -1].copy()


@pytest.fixture(scope="module")
def motor_and_drive():
    mp = seed_motor_params()
    sp = GridSupply(kind="vector", speed_bandwidth_Hz=1.0).to_nt(0.0, motor=mp, u_r=1.0,
                                                                  J_est=J_TEST)
    return mp.to_nt(), sp


def test_load_step_response_matches_the_closed_form(motor_and_drive):
    """PI gains Kp = 2aJ, Ki = a^2 J put both poles at -a: with ideal torque control a load
    step T_L gives dw(t) = -(T_L/J) t exp(-a t), the largest dip T_L/(J a e) at t = 1/a."""
    p, sp = motor_and_drive
    sp = sp._replace(w_ref=150.0)
    y0 = _settled(sp, p, 150.0)
    T_L = 60.0
    s = _drive(sp, p, T_L, y0, 2.0)
    t = np.linspace(0.0, 2.0, 2001)
    dw = s.sol(t)[4] - 150.0
    a = 2 * math.pi * 1.0
    cf = -(T_L / J_TEST) * t * np.exp(-a * t)
    assert dw.min() == pytest.approx(cf.min(), rel=0.02)
    assert t[np.argmin(dw)] == pytest.approx(1.0 / a, abs=0.01)
    assert np.abs(dw - cf).max() < 0.02 * abs(cf.min())
    assert abs(dw[-1]) < 0.01  # integral action: no steady error


def test_anti_windup_under_the_current_limit(motor_and_drive):
    """A 100 -> 150 rad/s step that saturates the current: the speed ramps at tau_max/J (the
    closed form while saturated) and, with back-calculation, overshoots less than the
    unsaturated closed form (1 + e^-2, 13.5 %); without anti-windup it overshoots far more."""
    p, sp = motor_and_drive
    sp = sp._replace(I_max=40.0, w_ref=100.0)
    y0 = _settled(sp, p, 100.0)
    K_t = 1.5 * p.z_p * p.L_M
    tau_max = K_t * sp.i_md_ref * math.sqrt(40.0 ** 2 - sp.i_md_ref ** 2)
    over = {}
    for k_aw in (sp.k_aw, 0.0):
        s = _drive(sp._replace(w_ref=150.0, k_aw=k_aw), p, 0.0, y0, 3.0)
        t = np.linspace(0.0, 3.0, 3001)
        w = s.sol(t)[4]
        k = (t > 0.05) & (t < 0.2)
        # the q current of the iron loss takes ~1.5 % of the torque current
        assert np.polyfit(t[k], w[k], 1)[0] == pytest.approx(tau_max / J_TEST, rel=0.03)
        over[k_aw] = (w.max() - 150.0) / 50.0
    assert over[sp.k_aw] < 0.05
    assert over[0.0] > 0.25


def test_voltage_limit_no_limit_cycle(seed_params):
    """At the converter's voltage limit (speed reference at synchronous speed, 380 V) a stiff
    speed loop neither limit-cycles nor loses the mean speed: the ripple falls with the
    bandwidth while the voltage sits on the limit."""
    base = vector_drive(seed_params)
    w_ref = seed_params.supply.frequency_Hz / seed_params.motor.pole_pairs * 2 * np.pi
    ripple = {}
    for bw in (1.0, 3.0, 8.0):
        q = replace(base, supply=replace(base.supply, speed_bandwidth_Hz=bw))
        r = simulate(q)
        c = r.last_cycle
        w = c["motor_speed_rad_s"]
        assert r.converged
        assert np.trapezoid(w, c["t_s"]) / np.ptp(c["t_s"]) == pytest.approx(w_ref, rel=2e-3)
        ripple[bw] = np.ptp(w) / np.mean(w)
        if bw > 1.0:
            assert c["phase_voltage_rms_V"].max() > 0.999 * 380.0 / math.sqrt(3)
            assert c["phase_voltage_rms_V"].max() < 1.0001 * 380.0 / math.sqrt(3)
    assert ripple[3.0] < ripple[1.0] / 3.0
    assert ripple[8.0] < ripple[3.0]


# ---------------------------------------------------------------------------------------
# flux schedules in the kernel (Fig. 3.19): Table 10 from kernel runs

def test_flux_schedule_interpolation():
    sp = GridSupply(kind="vector", flux_schedule=(1.0, 0.5, 0.8, 0.6)).to_nt(
        0.3, motor=seed_motor_params(), u_r=10.0)
    tab = np.array([1.0, 0.5, 0.8, 0.6, 1.0])
    for x in (0.0, 0.7, 1.6, 3.9, 6.1, 6.28318):
        f, df = flux_schedule_value(0.3 + x + 4 * np.pi, sp)
        assert f == pytest.approx(np.interp(x % (2 * np.pi), np.linspace(0, 2 * np.pi, 5), tab))
        k = min(int(x / (np.pi / 2)), 3)
        assert df == pytest.approx((tab[k + 1] - tab[k]) / (np.pi / 2))


@pytest.mark.parametrize("kw, match", [
    (dict(flux_schedule=(1.0, 0.5)), "supply.flux_schedule needs supply.kind"),
    (dict(kind="vector", flux_schedule=(1.0, 0.01)), r"supply.flux_schedule\[1\]"),
    (dict(kind="vector", flux_schedule=(1.0,)), "supply.flux_schedule has 1 values"),
    (dict(kind="vector", flux_schedule="1,2"), "supply.flux_schedule"),
    (dict(kind="vector", flux_filter_s=-1.0), "supply.flux_filter_s"),
])
def test_flux_schedule_bad_input(kw, match):
    with pytest.raises(ParameterError, match=match):
        GridSupply(**kw)


def test_flux_filter_faster_than_the_step_is_refused():
    # faster than the step resolves (hypothesis once found 2.2e-311 s overflowing 1/T_phi)
    for tiny in (2.225073858507e-311, 1e-6, 4.9e-3):
        with pytest.raises(ParameterError, match=r"supply.flux_filter_s = .* 0 \(no filter\)"):
            GridSupply(kind="vector", flux_filter_s=tiny)


def test_flux_schedule_round_trips_through_a_parameter_file(supply_through_file):
    back = supply_through_file(kind="vector", flux_schedule=(1.0, 0.6, 0.7), flux_filter_s=0.2)
    assert back.supply.flux_schedule == (1.0, 0.6, 0.7)
    assert back.supply.flux_filter_s == 0.2


@pytest.fixture(scope="module")
def kernel_runs(vec_result):
    from rodpump.energy.flux import run_flux_in_kernel

    o = optimize_flux(vec_result.params, result=vec_result)
    return o, run_flux_in_kernel(vec_result.params, o, vec_result)


def test_optimize_flux_api_with_kernel_runs(seed_params):
    o = optimize_flux(seed_params, kernel=True)
    assert set(o.kernel_runs) == {"rated", "seed", "optimal"}
    assert o.kernel_runs["optimal"].energy_J < o.kernel_runs["rated"].energy_J


def test_table_10_from_kernel_runs(kernel_runs):
    """The seed's and the DP trajectories run in the kernel's vector drive: the full dq model
    with the controllers gives the energy the flux-oriented model estimated (an independent
    model: ideal orientation, exact loss), the optimum is below the seed's heuristic and both
    below rated flux, the production is unchanged."""
    o, runs = kernel_runs
    for k in ("rated", "seed", "optimal"):
        v = runs[k]
        assert v.result.converged
        assert abs(v.result.energy_balance.relative_residual) < 1e-5
        assert v.energy_J == pytest.approx(v.model_energy_J, rel=1e-3)
        assert v.volume_per_cycle_m3 == pytest.approx(runs["rated"].volume_per_cycle_m3,
                                                      rel=0.005)
    assert runs["optimal"].energy_J < runs["seed"].energy_J < runs["rated"].energy_J
    assert runs["optimal"].motor_loss_J < runs["seed"].motor_loss_J < runs["rated"].motor_loss_J
    # the saving is the motor loss saved (same shaft work): loss difference ~ energy difference
    dE = runs["rated"].energy_J - runs["optimal"].energy_J
    dL = runs["rated"].motor_loss_J - runs["optimal"].motor_loss_J
    assert dE == pytest.approx(dL, rel=0.1)
    # the smaller magnetizing current also lowers the inverter's semiconductor loss
    assert runs["optimal"].converter_loss_J < runs["rated"].converter_loss_J


def test_kernel_flux_follows_the_filtered_reference(kernel_runs):
    """The seed's step reference through the kernel's T_phi low-pass: the kernel's rotor flux
    current follows the closed-form first-order response of the schedule."""
    o, runs = kernel_runs
    v = runs["seed"]
    c = v.result.last_cycle
    t = c["t_s"]
    ph = c["phi_rad"] - c["phi_rad"][0]
    sched = np.asarray(v.schedule)
    n = sched.size
    grid = np.arange(n + 1) * (2 * np.pi / n)     # the kernel interpolates the table linearly
    ref = np.interp(ph % (2 * np.pi), grid, np.append(sched, sched[0])) * o.limits.i_sd_n
    # exact periodic response of T dx/dt + x = ref (piecewise-linear ref ~ steps on the grid)
    T = v.T_phi_s
    x = np.empty_like(ref)
    xk = ref[-1]
    for _ in range(3):
        for k in range(t.size):
            x[k] = xk
            dt = t[k + 1] - t[k] if k + 1 < t.size else t[1] - t[0]
            xk = xk + (ref[k] - xk) * (1 - math.exp(-dt / T))
    err = np.abs(c["flux_current_A"] - x)
    assert np.percentile(err, 95) < 0.005 * o.limits.i_sd_n
    assert err.max() < 0.015 * o.limits.i_sd_n
    low = sched.min() * o.limits.i_sd_n
    assert c["flux_current_A"].min() == pytest.approx(low, rel=0.01)


# ---------------------------------------------------------------------------------------
# property-based: any valid schedule and state gives a finite, limited converter voltage



@settings(max_examples=60, deadline=None)
@given(sched=st.lists(st.floats(0.05, 1.5), min_size=2, max_size=50),
       T_phi=st.one_of(st.just(0.0), st.floats(5e-3, 10.0)), bw=st.floats(0.01, 20.0),
       state=st.lists(st.floats(-300.0, 300.0), min_size=4, max_size=4),
       w_m=st.floats(-50.0, 200.0), phi=st.floats(-100.0, 100.0),
       x_w=st.floats(-100.0, 100.0), x_f=st.floats(-1.0, 1.0))
def test_vector_control_outputs_are_finite_and_limited(sched, T_phi, bw, state, w_m, phi,
                                                        x_w, x_f):
    mp = seed_motor_params()
    sp = GridSupply(kind="vector", flux_schedule=sched, flux_filter_s=T_phi,
                    speed_bandwidth_Hz=bw).to_nt(0.1, motor=mp, u_r=30.0, J_est=2.0)
    out = vector_control(1.0, phi, w_m, *state, x_w, x_f, sp, mp.to_nt())
    assert all(math.isfinite(v) for v in out)
    assert math.hypot(out[0], out[1]) <= math.sqrt(2 / 3) * 380.0 * (1 + 1e-9)
    f, df = flux_schedule_value(phi, sp)
    assert min(sched) - 1e-12 <= f <= max(sched) + 1e-12 and math.isfinite(df)
