"""Compiled pieces of the emulation: the load-machine control laws, the bench plant and
the slow step of the real-time well model.

* :func:`load_torque_reference` - the load-machine torque reference of each strategy:
  the seed's proposed law, Eq. (4.21) with the scaling factor f_c of Eq. (4.18) and estimated
  inertia / friction (4.22); the inverse mechanical dynamics, Eq. (4.6); speed tracking with
  feed-forward compensation, Eq. (4.8); the compensator with disturbance estimate,
  Eqs. (4.9)-(4.16).  All torques are bench-scale [Nm]; ``M_s`` and ``J_em`` are the emulated
  installation's (full scale, referred to the motor shaft).
* :func:`bench_advance_dq` - the bench of Eq. (4.1), ``J dw_m/dt = M_m - M_e - f_v w_m``,
  with both machines simulated electrically: the project's dq induction-motor model with
  iron loss (:func:`rodpump.simulator.motor.motor_rhs`, Eqs. (1.3)/(3.40)) fed by the
  project's rotor-flux-oriented vector control (:func:`rodpump.simulator.supply.vector_control`,
  Eq. (3.45): decoupled current control of bandwidth ``current_bandwidth_Hz``, rated flux,
  current and voltage limits) used as a torque-controlled converter (see
  :func:`converter_voltage`), and, in ``speed`` mode, the drive converter's PI speed loop.
* :func:`bench_advance` - the reduced model of the same bench (``machine_model = "lag"``):
  each converter's torque loop a first-order lag of the current-loop bandwidth (ideal when
  its time constant is 0).  With decoupled current control the q-axis current obeys
  ``di_sq/dt = 2 pi f_bw (i_sq_ref - i_sq)`` exactly, so the lag *is* the dq model's torque
  response at constant flux, without iron loss and below the current/voltage limits
  (``tests/test_emulation.py`` checks the agreement).
* :func:`model_slow_step` - one slow step of the real-time well model (Section 4.6.2): the
  measured (or model) speed and crank angle are imposed on the integrated simulator's state,
  the load torque ``M_s`` and reduced inertia ``J_em`` of Eq. (4.17) are evaluated with the
  kernel's own right-hand side, then the fast subsystem (motor, rods, pump, reservoir) is
  advanced over the slow step by the kernel's RK4 with valve events (:func:`kernel.run`).
  No physics is copied: everything about the well comes from :mod:`rodpump.simulator`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rodpump.simulator import kernel as K
from rodpump.simulator.motor import motor_power, motor_rhs
from rodpump.simulator.pumping_unit import unit_state
from rodpump.simulator.supply import vector_control

PROPOSED, INVERSE, SPEED_TRACKING, DISTURBANCE = 0, 1, 2, 3
STRATEGY_CODES = {"proposed": PROPOSED, "inverse": INVERSE, "speed_tracking": SPEED_TRACKING,
                  "disturbance": DISTURBANCE}

# bench plant state x and parameter vector bp.  The lag model uses x[:5]; the dq model
# adds each machine's electrical state (i_s_d, i_s_q, i_m_d, i_m_q in its converter's
# flux-oriented frame) and each converter's torque trim.
X_W, X_THETA, X_MM, X_ME, X_PI = range(5)
N_X = 5
X_ED, X_EL, X_TRD, X_TRL = 5, 9, 13, 14
N_XE = 15
BP_J, BP_FV, BP_TD, BP_TL, BP_KP, BP_KI, BP_MMAX_D, BP_MMAX_L, BP_KTR, BP_TRMAX = range(10)
N_BP = 10
# electrical outputs of the dq bench (measurements): drive and load machine phase RMS
# voltage [V], phase RMS current [A], electrical input power [W]
E_UD, E_ID, E_PD, E_UL, E_IL, E_PL = range(6)
N_E = 6


@numba.njit(cache=True)
def load_torque_reference(strategy, w_m, M_m, M_s, J_em, w_em, a_em, a_meas, integ,
                          J_hat, fv_hat, f_c, kp):
    """Load-machine torque reference M_e [Nm] (bench scale).

    Parameters
    ----------
    strategy : int
        ``PROPOSED`` Eq. (4.21), ``INVERSE`` Eq. (4.6), ``SPEED_TRACKING`` Eq. (4.8),
        ``DISTURBANCE`` Eqs. (4.9)-(4.16).
    w_m : float
        Measured shaft speed [rad/s].
    M_m : float
        Measured (estimated) drive-machine torque [Nm].
    M_s : float
        Load torque of the emulated installation referred to the motor shaft, Eq. (4.17)
        (friction, transmission, unit, rods, inertial moment) [Nm].
    J_em : float
        Reduced inertia of the installation at the motor shaft, Eq. (4.17) [kg m^2].
    w_em, a_em : float
        Speed and acceleration of the emulated mechanism, Eq. (4.19) [rad/s], [rad/s^2].
    a_meas : float
        Filtered derivative of the measured speed (inverse law only) [rad/s^2].
    integ : float
        Integral part of the speed-tracking PI (4.8) [Nm].
    J_hat, fv_hat : float
        Estimated bench inertia and viscous friction, Eq. (4.22) [kg m^2], [Nm s/rad].
    f_c : float
        Torque scaling factor, Eq. (4.18) [-].
    kp : float
        Proportional gain of (4.8), ``h`` of (4.15) [Nm s/rad].
    """
    if strategy == PROPOSED:
        # Eq. (4.21) with estimated parameters
        return (1.0 - J_hat * f_c / J_em) * M_m + J_hat / J_em * M_s - fv_hat * w_m
    if strategy == INVERSE:
        # Eq. (4.6), scaled: the bench must look like J_em / f_c loaded by M_s / f_c
        return M_s / f_c + (J_em / f_c - J_hat) * a_meas - fv_hat * w_m
    # compensator u_c = (J_hat s + fv_hat) w_em, Eqs. (4.12)-(4.13), on the model's speed
    u_c = J_hat * a_em + fv_hat * w_em
    fb = kp * (w_m - w_em)            # -M_fr of Eq. (4.15): h (w_m - w_em)
    if strategy == SPEED_TRACKING:
        return M_m - u_c + fb + integ  # Eq. (4.8): PI speed loop G_t plus feed-forward
    return M_m - u_c + fb               # Eq. (4.16): M_e = M_m - u_c - M_fr


@numba.njit(cache=True)
def _clip(x, lim):
    if x > lim:
        return lim
    if x < -lim:
        return -lim
    return x


@numba.njit(cache=True)
def bench_advance(x, Mm_ref, Me_ref, w_ref, speed_mode, bp, dt, h_max):
    """Advance the bench of Eq. (4.1) by ``dt`` with references held (zero-order hold).

    ``x = [w_m, theta, M_m, M_e, pi_int]`` (shaft speed [rad/s], shaft angle [rad], drive and
    load machine torques [Nm], speed-PI integral [Nm]) is updated in place.  Torque loops
    are first-order lags ``dM/dt = (M_ref - M)/T`` solved exactly over each sub-step (``T = 0``:
    ideal, M = M_ref); the shaft speed is the exact solution of the linear equation with the
    sub-step's mean torque; references are limited to the converters' torque limits.
    """
    n = int(math.ceil(dt / h_max - 1e-9))
    if n < 1:
        n = 1
    h = dt / n
    J = bp[BP_J]
    fv = bp[BP_FV]
    for _ in range(n):
        w = x[X_W]
        if speed_mode:
            e = w_ref - w
            ref_d = _clip(bp[BP_KP] * e + x[X_PI], bp[BP_MMAX_D])
            # integrate with conditional anti-windup
            if abs(bp[BP_KP] * e + x[X_PI]) < bp[BP_MMAX_D] or e * x[X_PI] < 0.0:
                x[X_PI] += bp[BP_KI] * e * h
        else:
            ref_d = _clip(Mm_ref, bp[BP_MMAX_D])
        ref_l = _clip(Me_ref, bp[BP_MMAX_L])
        Mm0 = x[X_MM]
        Me0 = x[X_ME]
        if bp[BP_TD] > 0.0:
            Mm1 = ref_d + (Mm0 - ref_d) * math.exp(-h / bp[BP_TD])
        else:
            Mm1 = ref_d
            Mm0 = ref_d
        if bp[BP_TL] > 0.0:
            Me1 = ref_l + (Me0 - ref_l) * math.exp(-h / bp[BP_TL])
        else:
            Me1 = ref_l
            Me0 = ref_l
        tau = 0.5 * (Mm0 + Mm1) - 0.5 * (Me0 + Me1)
        if fv > 0.0:
            w_inf = tau / fv
            w1 = w_inf + (w - w_inf) * math.exp(-fv * h / J)
        else:
            w1 = w + tau * h / J
        x[X_THETA] += 0.5 * (w + w1) * h
        x[X_W] = w1
        x[X_MM] = Mm1
        x[X_ME] = Me1


@numba.njit(cache=True)
def model_outputs(t, y, mode, M, dy, aux):
    """Load torque M_s and reduced inertia J_em of the installation, Eq. (4.17), at state
    ``y`` (kernel layout); fills ``aux`` with the kernel's recorded outputs.

    ``M_s = tau_M - J_em dw/dt`` from the kernel's own mechanical equation: motor friction,
    transmission loss, rod load, unit and counterweight gravity and the inertial moment
    (1.20)-(1.21), all referred to the motor shaft [Nm].
    """
    K.rhs(t, y, mode, M, dy, aux)
    _, _, _, J_u, _, _ = unit_state(y[K.PHI], M.geom, M.masses, M.rods.m_top)
    u_r = M.trans.u_r
    J_em = M.well.J_const + J_u / (u_r * u_r)
    M_s = aux[15] - J_em * dy[K.W_M]
    return M_s, J_em


@numba.njit(cache=True)
def model_slow_step(y, mode, t, M, w_set, phi_set, set_phi, dt_fast, dt_slow, dy, aux, buf):
    """One slow step of the real-time model: impose speed ``w_set`` [rad/s] (and crank
    rotation ``phi_set`` [rad] if ``set_phi``), evaluate (M_s, J_em, aux) at ``t``, then
    advance the fast subsystem by ``dt_slow`` with the kernel at step ``dt_fast``.

    Returns ``(M_s, J_em, t_new, mode_new, status)``; ``status`` as :func:`kernel.run`
    (1 = reached the end of the slow step, 3 = diverged).
    """
    y[K.W_M] = w_set
    if set_phi:
        y[K.PHI] = phi_set
    M_s, J_em = model_outputs(t, y, mode, M, dy, aux)
    # np.int64: a bare constant would type as Literal[int] and compile the kernel once more
    t1, mode1, _, _, status = K.run(y, mode, t, M, dt_fast, 1e300, t + dt_slow - 0.5 * dt_fast,
                                    np.int64(1 << 60), buf)
    return M_s, J_em, t1, mode1, status


@numba.njit(cache=True)
def converter_voltage(tau_ref, w_m, i_sd, i_sq, i_md, i_mq, sp, mp):
    """Stator voltage of a torque-controlled vector-control converter [V], frame speed [rad/s].

    This is the kernel's own vector control (:func:`rodpump.simulator.supply.vector_control`,
    Eq. (3.45)) with its speed PI turned into a torque reference: with ``sp.w_ref = 0``,
    ``sp.Kp_w = 0``, ``sp.Ki_w = 1`` its torque reference ``Kp_w (w_ref - w_m) + Ki_w x_w``
    is the integrator state ``x_w``, so passing ``x_w = tau_ref`` gives ``tau_ref`` [Nm]
    (rated flux: no schedule, filter state 0).  Current control, decoupling, flux alignment
    and the current and voltage limits are the kernel's (one copy).
    """
    u_d, u_q, w_s, _, _ = vector_control(0.0, 0.0, w_m, i_sd, i_sq, i_md, i_mq, tau_ref, 0.0,
                                         sp, mp)
    return u_d, u_q, w_s


@numba.njit(cache=True)
def _limited(v, lim, dv):
    """Integrator clamp: no further integration beyond +-lim."""
    if (v >= lim and dv > 0.0) or (v <= -lim and dv < 0.0):
        return 0.0
    return dv


@numba.njit(cache=True)
def bench_rhs_dq(x, Mm_ref, Me_ref, w_ref, speed_mode, bp, sp_d, mp_d, sp_l, mp_l, dx):
    """Right-hand side of the electrical bench (state layout ``X_*``, ``N_XE``).

    Returns ``(tau_d, tau_l)``: the drive and load machines' electromagnetic torques [Nm]
    (positive in the direction of rotation; the load machine's braking torque of Eq. (4.1)
    is ``M_e = -tau_l``).
    """
    w = x[X_W]
    if speed_mode:
        e = w_ref - w
        raw = bp[BP_KP] * e + x[X_PI]
        ref_d = _clip(raw, bp[BP_MMAX_D])
        dx[X_PI] = bp[BP_KI] * e if (abs(raw) < bp[BP_MMAX_D] or e * x[X_PI] < 0.0) else 0.0
    else:
        ref_d = _clip(Mm_ref, bp[BP_MMAX_D])
        dx[X_PI] = 0.0
    ref_l = -_clip(Me_ref, bp[BP_MMAX_L])
    a = X_ED
    u_d, u_q, w_s = converter_voltage(ref_d + x[X_TRD], w, x[a], x[a + 1], x[a + 2], x[a + 3],
                                      sp_d, mp_d)
    d0, d1, d2, d3, tau_d = motor_rhs(x[a], x[a + 1], x[a + 2], x[a + 3], w, u_d, u_q, w_s,
                                      mp_d)
    dx[a], dx[a + 1], dx[a + 2], dx[a + 3] = d0, d1, d2, d3
    a = X_EL
    u_d, u_q, w_s = converter_voltage(ref_l + x[X_TRL], w, x[a], x[a + 1], x[a + 2], x[a + 3],
                                      sp_l, mp_l)
    d0, d1, d2, d3, tau_l = motor_rhs(x[a], x[a + 1], x[a + 2], x[a + 3], w, u_d, u_q, w_s,
                                      mp_l)
    dx[a], dx[a + 1], dx[a + 2], dx[a + 3] = d0, d1, d2, d3
    dx[X_W] = (tau_d + tau_l - bp[BP_FV] * w) / bp[BP_J]
    dx[X_THETA] = w
    dx[X_MM] = 0.0
    dx[X_ME] = 0.0
    # torque trim: the converter regulates its torque estimate (the model's torque), which
    # removes the offset that current control without iron-loss compensation leaves
    dx[X_TRD] = _limited(x[X_TRD], bp[BP_TRMAX] * bp[BP_MMAX_D], bp[BP_KTR] * (ref_d - tau_d))
    dx[X_TRL] = _limited(x[X_TRL], bp[BP_TRMAX] * bp[BP_MMAX_L], bp[BP_KTR] * (ref_l - tau_l))
    return tau_d, tau_l


@numba.njit(cache=True)
def bench_outputs_dq(x, Mm_ref, Me_ref, w_ref, speed_mode, bp, sp_d, mp_d, sp_l, mp_l, e):
    """Electrical measurements of both machines at state ``x`` into ``e`` (``E_*``) and the
    torques into ``x[X_MM]``, ``x[X_ME]``."""
    dx = np.empty(N_XE)
    tau_d, tau_l = bench_rhs_dq(x, Mm_ref, Me_ref, w_ref, speed_mode, bp, sp_d, mp_d, sp_l,
                                mp_l, dx)
    x[X_MM] = tau_d
    x[X_ME] = -tau_l
    w = x[X_W]
    for k in range(2):
        a = X_ED if k == 0 else X_EL
        sp = sp_d if k == 0 else sp_l
        mp = mp_d if k == 0 else mp_l
        if k == 0:
            if speed_mode:
                ref = _clip(bp[BP_KP] * (w_ref - w) + x[X_PI], bp[BP_MMAX_D])
            else:
                ref = _clip(Mm_ref, bp[BP_MMAX_D])
            ref += x[X_TRD]
        else:
            ref = -_clip(Me_ref, bp[BP_MMAX_L]) + x[X_TRL]
        u_d, u_q, _ = converter_voltage(ref, w, x[a], x[a + 1], x[a + 2], x[a + 3], sp, mp)
        P, _ = motor_power(x[a], x[a + 1], u_d, u_q)
        e[3 * k] = math.sqrt(0.5 * (u_d * u_d + u_q * u_q))
        e[3 * k + 1] = math.sqrt(0.5 * (x[a] * x[a] + x[a + 1] * x[a + 1]))
        e[3 * k + 2] = P


@numba.njit(cache=True)
def bench_advance_dq(x, Mm_ref, Me_ref, w_ref, speed_mode, bp, sp_d, mp_d, sp_l, mp_l, dt,
                     h_max, e):
    """Advance the electrical bench by ``dt`` [s] with references held (zero-order hold):
    classical RK4 at steps of at most ``h_max`` [s]; fills the measurements ``e`` and the
    torques ``x[X_MM]``, ``x[X_ME]`` at the end.  Returns False if the state diverged."""
    n = int(math.ceil(dt / h_max - 1e-9))
    if n < 1:
        n = 1
    h = dt / n
    N = x.shape[0]
    k1 = np.empty(N)
    k2 = np.empty(N)
    k3 = np.empty(N)
    k4 = np.empty(N)
    tmp = np.empty(N)
    for _ in range(n):
        bench_rhs_dq(x, Mm_ref, Me_ref, w_ref, speed_mode, bp, sp_d, mp_d, sp_l, mp_l, k1)
        for i in range(N):
            tmp[i] = x[i] + 0.5 * h * k1[i]
        bench_rhs_dq(tmp, Mm_ref, Me_ref, w_ref, speed_mode, bp, sp_d, mp_d, sp_l, mp_l, k2)
        for i in range(N):
            tmp[i] = x[i] + 0.5 * h * k2[i]
        bench_rhs_dq(tmp, Mm_ref, Me_ref, w_ref, speed_mode, bp, sp_d, mp_d, sp_l, mp_l, k3)
        for i in range(N):
            tmp[i] = x[i] + h * k3[i]
        bench_rhs_dq(tmp, Mm_ref, Me_ref, w_ref, speed_mode, bp, sp_d, mp_d, sp_l, mp_l, k4)
        for i in range(N):
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    bench_outputs_dq(x, Mm_ref, Me_ref, w_ref, speed_mode, bp, sp_d, mp_d, sp_l, mp_l, e)
    for i in range(N):
        if not math.isfinite(x[i]):
            return False
    return True
