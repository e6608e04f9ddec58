"""Power-hardware-in-the-loop (PHIL) emulation of the pumping well, Section 4.8 (Fig. 4.29).

The converter under test (the installation's drive; here the well's supply as the
integrated simulator models it: grid, V/f or vector control) is connected through a
coupling inductor ``L_c`` (resistance ``R_c``) to a *load converter*.  The real-time model
(the integrated simulator's kernel: motor, unit, rods, pump, reservoir) takes the
measured voltage of the converter under test and computes the motor's stator current; the
load converter forces the inductor current to follow it, so the converter under test
supplies the simulated motor's power.  The motor torque is then recovered from the power
and loss balance, Eqs. (4.31)-(4.33)::

    P_in   = u_a i_la + u_b i_lb + u_c i_lc  = 1.5 (u_d i_ld + u_q i_lq)        (4.31)
    P_loss = copper loss (4.32) [+ iron loss, Eq. (3.44), with the iron-loss motor]
    M_e    = (P_in - P_loss) / w_HiL                                              (4.33)

and the surface card follows from M_e and the simulated speed through (4.26)-(4.30)
(:func:`rodpump.diagnosis.surface_card_from_motor`), as Fig. 4.30.

Hardware model (what makes it PHIL rather than the model's own power):

* the load converter samples the voltage of the converter under test and the inductor
  current every ``dt_fast`` (its PWM period; averaged switching model) and applies
  ``v = u - j w_s L_c i_l - (k_p e + k_i \\int e)``, ``e = i_s,model - i_l``: decoupled PI
  current control in the synchronous frame of the converter under test with the gains of
  the project's active front end (:meth:`rodpump.drive.RectifierParams.gains`, internal
  model control ``k_p = a L``, ``k_i = a R``, ``a = 2 pi f_bw``) - the same circuit (grid
  voltage, inductor, converter) as the PWM rectifier of Chapter 3;
* the inductor ``L_c di_l/dt = u - R_c i_l - v - j w_s L_c i_l`` is integrated between
  samples (Heun), so the current lags the model's by the loop's finite bandwidth and the
  sampling;
* ``P_in`` is measured on the inductor current (4.31) and averaged over each slow step
  (an energy meter), ``P_loss`` from the model's currents; ``w_HiL`` is the model's mean
  speed over the step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from rodpump.errors import ParameterError, check_range
from rodpump.simulator import kernel as K
from rodpump.simulator.motor import copper_loss, motor_loss, motor_torque
from rodpump.simulator.supply import supply_output

__all__ = ["PhilParams", "PhilResult", "simulate_phil"]

#: recorded columns (one row per slow step; averages over the step where marked)
PHIL_NAMES = ("t_s", "phi_rad", "w_hil_rad_s", "p_in_W", "p_loss_W", "p_loss_copper_W",
              "tau_phil_Nm", "tau_phil_copper_Nm", "tau_motor_Nm", "i_track_rms_A",
              "p_model_W")
N_PHIL = len(PHIL_NAMES)


@dataclass(frozen=True)
class PhilParams:
    """The PHIL hardware of Fig. 4.29.

    Parameters
    ----------
    coupling_inductance_pu : float
        Coupling inductor as a fraction of the emulated motor's base impedance
        ``U_phase / I_rated`` at rated frequency [-], [0.01, 1]; default 0.1.
    coupling_q : float
        Quality factor ``w L_c / R_c`` of the inductor at rated frequency [-], [2, 1000].
    current_bandwidth_Hz : float
        Closed-loop bandwidth of the load converter's current control [Hz],
        [20, 0.1 / dt_fast]; default 500 (a 10 kHz converter).
    dt_fast_s : float
        Sampling (PWM) period of the load converter and step of the real-time model [s].
    slow_step_s : float
        Averaging period of the power measurement and of the recorded samples [s].
    """

    coupling_inductance_pu: float = 0.1
    coupling_q: float = 30.0
    current_bandwidth_Hz: float = 500.0
    dt_fast_s: float = 1e-4
    slow_step_s: float = 0.01

    def __post_init__(self):
        check_range("phil.coupling_inductance_pu", self.coupling_inductance_pu, 0.01, 1.0)
        check_range("phil.coupling_q", self.coupling_q, 2.0, 1000.0)
        dtf = check_range("phil.dt_fast_s", self.dt_fast_s, 1e-6, 1e-3, unit="s")
        check_range("phil.current_bandwidth_Hz", self.current_bandwidth_Hz, 20.0, 0.1 / dtf,
                    unit="Hz")
        dts = check_range("phil.slow_step_s", self.slow_step_s, dtf, 0.1, unit="s")
        n = dts / dtf
        if abs(n - round(n)) > 1e-6:
            raise ParameterError(f"phil.slow_step_s / phil.dt_fast_s = {n:g} must be an integer")

    def circuit(self, motor):
        """``(L_c [H], R_c [ohm], k_p [V/A], k_i [V/(A s)])`` for the emulated ``motor``
        (:class:`MotorParams`); the PI gains from the project's front-end design
        (:meth:`rodpump.drive.RectifierParams.gains`)."""
        from rodpump.drive import RectifierParams
        from rodpump.simulator.motor import rated_point

        I_n = float(rated_point(motor).stator_current_A)
        w_n = 2.0 * math.pi * motor.rated_frequency_Hz
        L_c = self.coupling_inductance_pu * motor.rated_phase_voltage_V / I_n / w_n
        R_c = w_n * L_c / self.coupling_q
        rp = RectifierParams(line_voltage_V=motor.rated_voltage_line_V,
                             frequency_Hz=motor.rated_frequency_Hz, L_H=L_c, R_ohm=R_c,
                             current_bandwidth_Hz=self.current_bandwidth_Hz,
                             voltage_bandwidth_Hz=min(15.0, self.current_bandwidth_Hz / 5),
                             switching_frequency_Hz=1.0 / self.dt_fast_s)
        kp, ki, _, _ = rp.gains()
        return L_c, R_c, kp, ki


@numba.njit(cache=True)
def phil_run(y, mode, t, M, n_slow, n_fast, dt_fast, L_c, R_c, kp, ki, out):
    """The PHIL loop: the kernel (the real-time model, one fast step at a time) fed by the
    converter under test, the load converter's current control and the coupling inductor.
    Fills ``out[n_slow, N_PHIL]``; returns ``(t, mode, status)`` (status 3: diverged)."""
    buf = np.empty((1, K.N_AUX))
    mp = M.motor
    # the load converter starts tracking (inductor current = model current, integrators at
    # the steady-state voltage drop)
    i_ld = y[K.I_SD]
    i_lq = y[K.I_SQ]
    xi_d = R_c * i_ld
    xi_q = R_c * i_lq
    for k in range(n_slow):
        t0 = t
        phi0 = y[K.PHI]
        e_in = 0.0
        e_loss = 0.0
        e_cu = 0.0
        e_tau = 0.0
        e_mod = 0.0
        e_w = 0.0
        e_track = 0.0
        for _ in range(n_fast):
            i_sd, i_sq, i_md, i_mq, w = y[K.I_SD], y[K.I_SQ], y[K.I_MD], y[K.I_MQ], y[K.W_M]
            # voltage of the converter under test (the well's supply), measured
            u_d, u_q, w_s, _, _ = supply_output(t, y[K.PHI], w, i_sd, i_sq, i_md, i_mq,
                                                y[K.X_W], y[K.X_F], M.grid, mp)
            # load converter: decoupled PI in the synchronous frame, sampled, held
            e_d = i_sd - i_ld
            e_q = i_sq - i_lq
            v_d = u_d + w_s * L_c * i_lq - (kp * e_d + xi_d)
            v_q = u_q - w_s * L_c * i_ld - (kp * e_q + xi_q)
            xi_d += ki * e_d * dt_fast
            xi_q += ki * e_q * dt_fast
            # coupling inductor, Heun over the step (u and v held)
            d1 = (u_d - R_c * i_ld - v_d + w_s * L_c * i_lq) / L_c
            q1 = (u_q - R_c * i_lq - v_q - w_s * L_c * i_ld) / L_c
            a_d = i_ld + dt_fast * d1
            a_q = i_lq + dt_fast * q1
            d2 = (u_d - R_c * a_d - v_d + w_s * L_c * a_q) / L_c
            q2 = (u_q - R_c * a_q - v_q - w_s * L_c * a_d) / L_c
            j_d = i_ld + 0.5 * dt_fast * (d1 + d2)
            j_q = i_lq + 0.5 * dt_fast * (q1 + q2)
            # (4.31) on the inductor current, trapezoid over the step
            p_in = 0.75 * (u_d * (i_ld + j_d) + u_q * (i_lq + j_q))
            i_ld, i_lq = j_d, j_q
            # losses (4.32) [+ iron] and the model's own quantities at the step start
            e_loss += motor_loss(i_sd, i_sq, i_md, i_mq, w, mp) * dt_fast
            e_cu += copper_loss(i_sd, i_sq, i_md, i_mq, mp) * dt_fast
            e_mod += 1.5 * (u_d * i_sd + u_q * i_sq) * dt_fast
            e_in += p_in * dt_fast
            e_w += w * dt_fast
            e_tau += motor_torque(i_sd, i_sq, i_md, i_mq, mp, w) * dt_fast
            e_track += ((i_sd - i_ld) ** 2 + (i_sq - i_lq) ** 2) * 0.5 * dt_fast
            # np.int64: the kernel compiled for the simulator (a bare constant: once more)
            t_new, mode, _, _, status = K.run(y, mode, t, M, dt_fast, 1e300,
                                              t + 0.5 * dt_fast, np.int64(1 << 60), buf)
            if status == 3:
                return t, mode, 3
            t = t_new
        T = t - t0
        w_hil = e_w / T
        out[k, 0] = 0.5 * (t0 + t)
        out[k, 1] = 0.5 * (phi0 + y[K.PHI])
        out[k, 2] = w_hil
        out[k, 3] = e_in / T
        out[k, 4] = e_loss / T
        out[k, 5] = e_cu / T
        out[k, 6] = (e_in - e_loss) / T / w_hil                      # (4.33)
        out[k, 7] = (e_in - e_cu) / T / w_hil                        # (4.33), (4.32) only
        out[k, 8] = e_tau / T
        out[k, 9] = math.sqrt(e_track / T)
        out[k, 10] = e_mod / T
    return t, mode, 0


@dataclass
class PhilResult:
    """Records of :func:`simulate_phil` (arrays, one sample per slow step) and the circuit."""

    records: dict
    L_c_H: float
    R_c_ohm: float
    phil: PhilParams


def simulate_phil(params, start, duration_s: float, phil: PhilParams | None = None
                  ) -> PhilResult:
    """Run the PHIL emulation of installation ``params`` from the periodic steady state
    ``start`` (:func:`rodpump.simulate`) for ``duration_s`` [s]."""
    from rodpump.errors import SimulationError
    from rodpump.simulator.well import build_model, max_stable_dt

    phil = phil or PhilParams()
    M, _ = build_model(params, start.n_elements)
    dt_max, why = max_stable_dt(M)
    if phil.dt_fast_s > dt_max:
        raise ParameterError(f"phil.dt_fast_s = {phil.dt_fast_s:g} s is too large for this "
                             f"well ({why}); allowed range [1e-06, {dt_max:.3g}] s")
    duration_s = check_range("duration_s", duration_s, phil.slow_step_s, 3600.0, unit="s")
    L_c, R_c, kp, ki = phil.circuit(params.motor)
    y = np.array(start.final_state, dtype=float)
    mode = int(start.final_mode)
    t = float(start.last_cycle["t_s"][-1])
    n_fast = int(round(phil.slow_step_s / phil.dt_fast_s))
    n_slow = int(round(duration_s / phil.slow_step_s))
    out = np.zeros((n_slow, N_PHIL))
    t0 = t
    _, _, status = phil_run(y, mode, t, M, n_slow, n_fast, phil.dt_fast_s, L_c, R_c, kp, ki,
                            out)
    if status == 3:
        raise SimulationError("the PHIL real-time model diverged")
    rec = {n: out[:, i].copy() for i, n in enumerate(PHIL_NAMES)}
    rec["t_s"] = rec["t_s"] - t0
    return PhilResult(rec, L_c, R_c, phil)
