"""Bench machines and bench parameters (Chapter 4, section 4.6.1).

The seed's bench is two 4AMA80B4Y3 induction machines (1.5 kW, efficiency 77 %) on a common
shaft, each fed by an ABB ACS580 converter: the *drive machine* plays the installation's motor,
the *load machine* reproduces the well's torque.  The dissertation gives only the type, the
power and the efficiency; the equivalent-circuit values below are chosen (not measured) so
that the project's motor model (:mod:`rodpump.simulator.motor`, one copy of the physics) gives
the catalogue data of a 4A80B4 class machine at 380 V, 50 Hz: 1.5 kW at about 7 % slip,
efficiency 0.77, power factor 0.84, breakdown torque about twice rated, rotor inertia
3.2e-3 kg m^2.  Check with ``rated_point(machine_4ama80b4())``.

Each machine sits behind a converter (``machine_model``):

* ``"dq"`` (default): the machine is the project's dq induction-motor model with iron loss
  (:func:`rodpump.simulator.motor.motor_rhs`) behind the project's rotor-flux-oriented
  vector control (:func:`rodpump.simulator.supply.vector_control`, the ``supply.kind =
  "vector"`` converter of the kernel) used in torque mode, its current loop of bandwidth
  ``*_torque_bandwidth_Hz`` (the supply's ``current_bandwidth_Hz``, allowed [5, 300] Hz);
  a slow integral trim (a tenth of that bandwidth, ``torque_trim``) on the torque estimate
  removes the offset of iron loss that the current control does not compensate.  Speed,
  torques, voltages, currents and powers are all simulated.
* ``"lag"``: the documented reduced model of the same loop, a first-order torque lag of the
  same bandwidth (``inf`` = ideal, unity gain, as the seed assumes after Eq. (4.22)); no
  electrical state (voltages and currents are not available).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from rodpump.errors import ParameterError, allowed_range, check_range, not_in_range
from rodpump.simulator.motor import MotorParams, rated_point

__all__ = ["BenchParams", "machine_4ama80b4", "DRIVE_MODES", "STRATEGIES", "MACHINE_MODELS",
           "converter_nt", "machine_steady_state"]

#: drive-machine control modes: ``motor`` - the drive converter's torque reference is the
#: installation motor's torque (the project's dq motor model, Eq. (1.3), fed by the well's
#: supply) divided by f_c, so the drive machine behaves as the installation's motor;
#: ``speed`` - the drive converter regulates speed (PI) to a constant reference, as the
#: seed's ACS580 in speed mode (Section 4.6.3).
DRIVE_MODES = ("motor", "speed")

#: load-machine control laws: ``proposed`` Eq. (4.21); ``inverse`` Eq. (4.6);
#: ``speed_tracking`` Eq. (4.8) with PI feedback and feed-forward; ``disturbance``
#: Eqs. (4.9)-(4.16) (compensator (4.12) and disturbance estimate (4.15)).
STRATEGIES = ("proposed", "inverse", "speed_tracking", "disturbance")

#: converter/machine models: ``dq`` electrical (motor model + vector control), ``lag``
#: first-order torque loop (reduced model)
MACHINE_MODELS = ("dq", "lag")
#: current-loop bandwidth range of the project's vector control (supply.current_bandwidth_Hz)
DQ_BANDWIDTH_RANGE_HZ = (5.0, 300.0)


def machine_4ama80b4() -> MotorParams:
    """A 4AMA80B4Y3-class 1.5 kW, 4-pole, 380 V, 50 Hz induction machine (chosen values, see
    the module docstring) as :class:`~rodpump.simulator.motor.MotorParams`."""
    return MotorParams(R_s_ohm=6.5, R_r_ohm=4.6, L_s_H=0.40, L_r_H=0.40, L_m_H=0.38,
                       pole_pairs=2, J_rotor_kgm2=0.0032, B_friction_Nms=2e-4, R_fe_ohm=1200.0,
                       rated_voltage_line_V=380.0, rated_frequency_Hz=50.0, rated_power_W=1500.0)


def _pos(name, v, lo=0.0, hi=None, unit="", lo_open=True):
    return check_range(f"bench.{name}", v, lo, hi, unit=unit, lo_open=lo_open)


@dataclass(frozen=True)
class BenchParams:
    """The emulation bench: machines, shaft, converters, measurements and the control law.

    Parameters
    ----------
    drive_machine, load_machine : MotorParams
        The two machines on the common shaft (default: the 4AMA80B4Y3 pair).
    coupling_inertia_kgm2 : float
        Coupling and torque-sensor inertia on the shaft [kg m^2], >= 0.
    drive_torque_bandwidth_Hz, load_torque_bandwidth_Hz : float
        -3 dB bandwidth of each converter's torque loop [Hz], (0.1, inf]; ``inf`` = ideal.
    machine_model : str
        ``dq`` (electrical machines behind vector control, default) or ``lag`` (first-order
        torque loops, the reduced model); see the module docstring.
    torque_trim : bool
        ``dq`` only: the converters' integral torque trim (default True).
    torque_limit_factor : float
        Converter torque limit as a multiple of the machine's rated torque [-], [0.5, 5].
    drive_mode : str
        ``motor`` or ``speed`` (see :data:`DRIVE_MODES`).
    speed_kp_Nms, speed_ki_Nm : float
        Drive converter speed PI in ``speed`` mode [Nm s/rad], [Nm/rad], >= 0.
    speed_reference_rad_s : float or None
        Speed reference in ``speed`` mode [rad/s]; default: the installation motor's rated speed.
    strategy : str
        Load-machine control law (see :data:`STRATEGIES`).
    f_c : float or None
        Torque scaling factor M_n1 / M_n2, Eq. (4.18) [-]; default from the rated torques.
    J_hat_factor, fv_hat_factor : float
        Estimated bench inertia and friction as multiples of the true ones, Eq. (4.22) [-].
    feedback_kp_Nms, feedback_ki_Nm : float
        PI gains of the speed-tracking law (4.8); ``feedback_kp_Nms`` is also ``h`` of (4.15).
    accel_filter_s : float
        Time constant of the first-order filter on the differentiated speed of the inverse
        law (4.6) [s], >= 0.
    dt_slow_s : float
        Step of the slow subsystem (emulation law, I/O), Section 4.6.2 [s]; default 0.01.
    dt_fast_s : float
        Step of the fast subsystem (rods, pump, reservoir; the kernel) [s]; default 1e-4.
    speed_noise_rad_s, torque_noise_Nm : float
        Standard deviation of the measured speed and drive-torque noise [rad/s], [Nm], >= 0.
    speed_observer_Hz : float or None
        Bandwidth of the bench PC's speed observer [Hz], [0, 0.2 / dt_slow_s]; 0 = raw
        measured speed; ``None`` (default): 0.1 / dt_slow_s (10 Hz at the seed's 0.01 s)
        when the speed measurement is not ideal (encoder or noise), else 0.  See
        :class:`rodpump.emulation.controller.SpeedObserver`.
    encoder_ppr : int
        Encoder pulses per revolution (x4 decoding); 0 = ideal speed measurement.  The seed's
        E40S6-1000 has 1000.
    seed : int
        Seed of the measurement noise.
    """

    drive_machine: MotorParams = field(default_factory=machine_4ama80b4)
    load_machine: MotorParams = field(default_factory=machine_4ama80b4)
    coupling_inertia_kgm2: float = 0.0008
    drive_torque_bandwidth_Hz: float = 200.0
    load_torque_bandwidth_Hz: float = 200.0
    machine_model: str = "dq"
    torque_trim: bool = True
    torque_limit_factor: float = 2.0
    drive_mode: str = "motor"
    speed_kp_Nms: float = 2.0
    speed_ki_Nm: float = 20.0
    speed_reference_rad_s: float | None = None
    strategy: str = "proposed"
    f_c: float | None = None
    J_hat_factor: float = 1.0
    fv_hat_factor: float = 1.0
    feedback_kp_Nms: float = 0.5
    feedback_ki_Nm: float = 5.0
    accel_filter_s: float = 0.02
    dt_slow_s: float = 0.01
    dt_fast_s: float = 1e-4
    speed_noise_rad_s: float = 0.0
    torque_noise_Nm: float = 0.0
    encoder_ppr: int = 0
    speed_observer_Hz: float | None = None
    seed: int = 0

    def __post_init__(self):
        s = lambda n, v: object.__setattr__(self, n, v)  # noqa: E731
        if not isinstance(self.drive_machine, MotorParams) or \
                not isinstance(self.load_machine, MotorParams):
            raise ParameterError("bench.drive_machine / bench.load_machine must be MotorParams")
        s("coupling_inertia_kgm2", _pos("coupling_inertia_kgm2", self.coupling_inertia_kgm2,
                                        0.0, 10.0, "kg m^2", lo_open=False))
        for n in ("drive_torque_bandwidth_Hz", "load_torque_bandwidth_Hz"):
            v = getattr(self, n)
            try:
                fv = float(v)
            except (TypeError, ValueError):
                raise not_in_range(f"bench.{n}", v, "a number",
                                   allowed_range(0.1, 1e5, unit="Hz (or inf)")) from None
            if fv != math.inf:
                fv = check_range(f"bench.{n}", fv, 0.1, 1e5, unit="Hz (or inf)")
            s(n, fv)
        if self.machine_model not in MACHINE_MODELS:
            raise ParameterError(f"bench.machine_model = {self.machine_model!r} is not one of "
                                 f"{', '.join(MACHINE_MODELS)}")
        if self.machine_model == "dq":
            lo, hi = DQ_BANDWIDTH_RANGE_HZ
            for n in ("drive_torque_bandwidth_Hz", "load_torque_bandwidth_Hz"):
                v = getattr(self, n)
                if not lo <= v <= hi:
                    raise ParameterError(
                        f"bench.{n} = {v:g} Hz is outside the allowed range [{lo:g}, {hi:g}] Hz "
                        f"of the vector-controlled converter (bench.machine_model = 'dq'); "
                        f"an ideal loop (inf) needs bench.machine_model = 'lag'")
        if not isinstance(self.torque_trim, (bool, np.bool_)):
            raise ParameterError(f"bench.torque_trim = {self.torque_trim!r} must be true or false")
        s("torque_limit_factor", check_range("bench.torque_limit_factor",
                                             self.torque_limit_factor, 0.5, 5.0))
        if self.drive_mode not in DRIVE_MODES:
            raise ParameterError(f"bench.drive_mode = {self.drive_mode!r} is not one of "
                                 f"{', '.join(DRIVE_MODES)}")
        if self.strategy not in STRATEGIES:
            raise ParameterError(f"bench.strategy = {self.strategy!r} is not one of "
                                 f"{', '.join(STRATEGIES)}")
        s("speed_kp_Nms", _pos("speed_kp_Nms", self.speed_kp_Nms, 0.0, 1e3, "Nm s/rad", False))
        s("speed_ki_Nm", _pos("speed_ki_Nm", self.speed_ki_Nm, 0.0, 1e5, "Nm/rad", False))
        if self.speed_reference_rad_s is not None:
            s("speed_reference_rad_s", _pos("speed_reference_rad_s",
                                            self.speed_reference_rad_s, 0.0, 1000.0, "rad/s"))
        if self.f_c is not None:
            s("f_c", _pos("f_c", self.f_c, 0.0, 1e4))
        s("J_hat_factor", check_range("bench.J_hat_factor", self.J_hat_factor, 0.1, 10.0))
        s("fv_hat_factor", check_range("bench.fv_hat_factor", self.fv_hat_factor, 0.0, 10.0))
        s("feedback_kp_Nms", _pos("feedback_kp_Nms", self.feedback_kp_Nms, 0.0, 1e3,
                                  "Nm s/rad", False))
        s("feedback_ki_Nm", _pos("feedback_ki_Nm", self.feedback_ki_Nm, 0.0, 1e5, "Nm/rad",
                                 False))
        s("accel_filter_s", _pos("accel_filter_s", self.accel_filter_s, 0.0, 10.0, "s", False))
        s("dt_slow_s", check_range("bench.dt_slow_s", self.dt_slow_s, 1e-5, 0.1, unit="s"))
        s("dt_fast_s", check_range("bench.dt_fast_s", self.dt_fast_s, 1e-6, 0.01, unit="s"))
        if self.dt_fast_s > self.dt_slow_s:
            raise ParameterError(f"bench.dt_fast_s = {self.dt_fast_s:g} s must not exceed "
                                 f"bench.dt_slow_s = {self.dt_slow_s:g} s")
        n_fast = self.dt_slow_s / self.dt_fast_s
        if abs(n_fast - round(n_fast)) > 1e-6:
            raise ParameterError(f"bench.dt_slow_s / bench.dt_fast_s = {n_fast:g} must be an "
                                 f"integer (fast steps per slow step)")
        s("speed_noise_rad_s", _pos("speed_noise_rad_s", self.speed_noise_rad_s, 0.0, 100.0,
                                    "rad/s", False))
        s("torque_noise_Nm", _pos("torque_noise_Nm", self.torque_noise_Nm, 0.0, 100.0, "Nm",
                                  False))
        ppr = self.encoder_ppr
        try:
            ok = not isinstance(ppr, bool) and float(ppr).is_integer() and 0 <= ppr <= 10**6
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ParameterError(f"bench.encoder_ppr = {ppr!r} is not an integer in the allowed "
                                 f"range [0, 1000000]")
        s("encoder_ppr", int(ppr))
        if self.speed_observer_Hz is not None:
            s("speed_observer_Hz", check_range("bench.speed_observer_Hz", self.speed_observer_Hz,
                                               0.0, 0.2 / self.dt_slow_s, unit="Hz"))
        sd = self.seed
        if isinstance(sd, bool) or not isinstance(sd, (int, np.integer)) or \
                not 0 <= sd <= 2**32 - 1:
            raise ParameterError(f"bench.seed = {sd!r} is not an integer in the allowed range "
                                 f"[0, 4294967295]")

    # -- derived -----------------------------------------------------------------------
    @property
    def J_kgm2(self) -> float:
        """Total bench inertia J = J_m + J_L (+ coupling), Eq. (4.1) [kg m^2]."""
        return (self.drive_machine.J_rotor_kgm2 + self.load_machine.J_rotor_kgm2
                + self.coupling_inertia_kgm2)

    @property
    def f_v_Nms(self) -> float:
        """Total viscous friction f_v = f_vm + f_vL, Eq. (4.1) [Nm s/rad]."""
        return self.drive_machine.B_friction_Nms + self.load_machine.B_friction_Nms

    def rated_torque_Nm(self, which: str = "drive") -> float:
        m = self.drive_machine if which == "drive" else self.load_machine
        return float(rated_point(m).shaft_torque_Nm)

    def scaling_factor(self, installation_motor: MotorParams) -> float:
        """f_c = M_n1 / M_n2, Eq. (4.18): the installation motor's rated torque over the bench
        drive machine's."""
        if self.f_c is not None:
            return float(self.f_c)
        return float(rated_point(installation_motor).shaft_torque_Nm) / self.rated_torque_Nm()

    @property
    def observer_Hz(self) -> float:
        """The speed observer's bandwidth in use [Hz] (see ``speed_observer_Hz``)."""
        if self.speed_observer_Hz is not None:
            return float(self.speed_observer_Hz)
        ideal = self.encoder_ppr == 0 and self.speed_noise_rad_s == 0.0
        return 0.0 if ideal else 0.1 / self.dt_slow_s

    def replace(self, **kw) -> BenchParams:
        return replace(self, **kw)


def flux_for_top_speed(machine: MotorParams, sp, w_top_rad_s: float) -> float:
    """Flux-current reference [A] (amplitude) that gives the most torque at speed
    ``w_top_rad_s`` [rad/s] within the converter's current limit ``sp.I_max`` and voltage
    limit ``sp.U_max``, and not above the rated flux ``sp.i_md_ref``.

    The bench machines run at the emulated motor's speed, up to its synchronous speed, which
    is above their own rated speed: at rated flux the 380 V converter runs out of voltage
    (the kernel's vector control has no field weakening), so the converters are given this
    fixed, lower flux reference.  Steady state of the field-oriented machine (Eq. (3.45)):
    ``u_d = R_s i_m - w_s sigma L_s i_sq``, ``u_q = R_s i_sq + w_s L_s i_m``,
    ``w_s = z_p w + i_sq / (T_r i_m)``, ``tau = 1.5 z_p L_M i_m i_sq`` (iron loss neglected
    in this design step; the simulation has it).
    """
    mp = machine.to_nt()
    u_max = math.sqrt(2.0 / 3.0) * sp.U_max
    i_m = np.linspace(0.05, 1.0, 400) * sp.i_md_ref
    lo = np.zeros_like(i_m)
    hi = np.sqrt(np.maximum(sp.I_max ** 2 - i_m ** 2, 0.0))
    for _ in range(60):
        iq = 0.5 * (lo + hi)
        ws = mp.z_p * w_top_rad_s + iq / (mp.T_r * i_m)
        ud = mp.R_s * i_m - ws * mp.sigma * mp.L_s * iq
        uq = mp.R_s * iq + ws * mp.L_s * i_m
        ok = np.hypot(ud, uq) <= u_max
        lo = np.where(ok, iq, lo)
        hi = np.where(ok, hi, iq)
    return float(i_m[np.argmax(i_m * lo)])


def converter_nt(machine: MotorParams, bandwidth_Hz: float, w_top_rad_s: float | None = None):
    """The compiled parameters (:class:`rodpump.simulator.supply.GridNT`) of a bench
    converter: the kernel's vector control (``supply.kind = "vector"``) for ``machine`` at
    its rated voltage and frequency with current-loop bandwidth ``bandwidth_Hz`` [Hz], its
    speed PI set up as a torque reference (see
    :func:`rodpump.emulation.core.converter_voltage`), and the flux reference of
    :func:`flux_for_top_speed` at ``w_top_rad_s`` (default: the machine's synchronous speed).
    """
    from rodpump.simulator.supply import GridSupply

    sup = GridSupply(line_voltage_V=machine.rated_voltage_line_V,
                     frequency_Hz=machine.rated_frequency_Hz, kind="vector",
                     current_bandwidth_Hz=bandwidth_Hz)
    nt = sup.to_nt(motor=machine, u_r=1.0, J_est=1.0)
    w_top = machine.synchronous_speed_rad_s if w_top_rad_s is None else float(w_top_rad_s)
    i_md = flux_for_top_speed(machine, nt, w_top)
    return nt._replace(w_ref=0.0, Kp_w=0.0, Ki_w=1.0, u_r=1.0, phi_b=0.0, i_md_ref=i_md)


def machine_steady_state(tau_Nm: float, w_m: float, sp, mp):
    """Electrical steady state of a vector-controlled machine at torque ``tau_Nm`` [Nm] and
    speed ``w_m`` [rad/s] in the converter's rotor-flux frame: ``(i_s_d, i_s_q, i_m_d,
    i_m_q, trim)`` [A], [Nm].

    Rated flux ``i_m = i_s_d = i_md_ref``, ``i_m_q = 0``; the torque of Eq. (3.40),
    ``1.5 z_p L_M i_m (i_s_q - i_fe_q)`` with ``i_fe_q = k_fe (i_s_q + w T_r i_m)``, solved
    for ``i_s_q``; ``trim`` is the converter's torque-trim state that holds it.
    """
    i_m = sp.i_md_ref
    K_t = 1.5 * mp.z_p * mp.L_M
    wT = mp.z_p * w_m * mp.T_r
    i_sq = (tau_Nm / (K_t * i_m) + mp.k_fe * wT * i_m) / (1.0 - mp.k_fe)
    return i_m, i_sq, i_m, 0.0, K_t * i_m * i_sq - tau_Nm
