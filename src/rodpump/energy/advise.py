"""Energy advisor: the operating choices an operator has, each simulated, at held production.

:func:`advise` searches, for one well, the levers an operator can actually pull and reports
each against today's operation in energy per volume, production, peak gearbox torque
against the rating, top-rod Goodman loading, pump fillage and yearly energy cost:

* **pumping speed** (SPM): a motor-sheave change on a direct-on-line well, the converter's
  frequency on a converter-fed one;
* **pump-off control**: pumping until the fillage falls to a set point, then idling while
  the fluid level recovers through the reservoir's inflow (Eqs. (1.26)/(1.27));
* **counterweight position**, with a peak-torque guard and a "not worth moving" threshold;
* **drive**: direct on line, V/f converter or vector control, with a diode or an active
  (regenerating) front end, net of the inverter's semiconductor losses
  (:mod:`rodpump.drive.losses`) and of the front end (:mod:`rodpump.drive.rectifier`);
  regeneration is credited only where the front end can return it;
* **flux trajectory** of the vector drive (the dynamic-programming optimum of
  :mod:`rodpump.energy.flux`, Eq. (3.59), run in the kernel);
* **stroke length**: the unit's other crank holes, the speed set to hold the production and
  the counterweight rebalanced;
* **in-stroke speed profile** on a V/f converter at the same cycle time: four shapes
  (:data:`rodpump.energy.speed.SHAPES`) in both directions, each with the counterweight
  rebalanced;
* a **joint optimum** over speed, counterweight and drive by coordinate search, checked by
  brute force on a coarse grid (the gap is reported).

Every figure comes from a full simulation of the integrated kernel
(:func:`rodpump.simulator.simulation.simulate`) of the settings it describes, run to the
periodic steady state with the fluid level in balance with the reservoir; pump-off control
is assembled from kernel runs at held fluid levels and the annulus mass balance (see
:func:`pump_off_control`).  :meth:`EnergyAdvice.recommended_params` gives the parameters to
run the recommendation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from rodpump.errors import ParameterError, check_range

__all__ = ["Option", "EnergyAdvice", "advise", "evaluate", "pump_off_control", "pump_off_cycle",
           "restart_energy_J", "FRONT_ENDS", "DRIVES"]

G = 9.80665
#: drives the advisor compares: direct on line, scalar V/f converter, vector control
DRIVES = ("dol", "vf", "vector")
#: converter front ends: diode rectifier with braking chopper, active (PWM) rectifier
FRONT_ENDS = ("diode", "active")
#: tensile strength of grade D rods (API Spec 11B), for the top-rod Goodman loading [Pa]
GRADE_D_TENSILE_PA = 115000.0 * 6894.757293168361
#: the advisor's default "not worth it" threshold on energy per volume [%]
MIN_SAVING_PERCENT = 1.0


@dataclass(frozen=True)
class Option:
    """One operating choice, simulated.

    Attributes
    ----------
    name : str                what it is, in words
    lever : str               "today", "spm", "pump-off", "stroke", "counterweight", "drive",
                              "flux", "speed-profile", "joint"
    settings : dict           what differs from today (parameter keys -> values, SI; and
                              ``drive``, ``front_end``, pump-off ``fillage_set_point``,
                              ``idle_fraction``)
    spm : float               strokes per minute while pumping [1/min]
    m3_per_day : float        liquid delivered to the surface [m^3/d]
    kwh_per_m3 : float | None grid energy per volume [kWh/m^3]; None when not producing
    grid_energy_per_day_kwh : float  [kWh/d]
    peak_gearbox_torque_Nm : float   [Nm]
    goodman_loading : float   top-rod peak stress / API RP 11BR allowable (grade D, SF 1) [-]
    fillage : float           pump fillage while pumping [-]
    runtime_fraction : float  share of the day the unit runs (pump-off control < 1) [-]
    cost_per_year : float     grid energy cost at the advice's price [currency/yr]
    drive, front_end : str    supply of the option
    params : WellParams       the parameters that were simulated (the pumping part)
    notes : tuple of str
    """

    name: str
    lever: str
    settings: dict
    spm: float
    m3_per_day: float
    kwh_per_m3: float | None
    grid_energy_per_day_kwh: float
    peak_gearbox_torque_Nm: float
    goodman_loading: float
    fillage: float
    runtime_fraction: float
    cost_per_year: float
    drive: str
    front_end: str
    params: object = field(repr=False, compare=False, default=None)
    notes: tuple = ()
    #: counterweight radius that balances this run's torque peaks, Gibbs (3.7) [m]
    balance_radius_m: float = float("nan")

    def saving_percent(self, today: Option) -> float | None:
        """Energy-per-volume saving against ``today`` [%] (positive: less energy)."""
        if self.kwh_per_m3 is None or today.kwh_per_m3 is None:
            return None
        return 100.0 * (1.0 - self.kwh_per_m3 / today.kwh_per_m3)

    def to_dict(self) -> dict:
        return {"name": self.name, "lever": self.lever, "settings": dict(self.settings),
                "spm": self.spm, "m3_per_day": self.m3_per_day, "kwh_per_m3": self.kwh_per_m3,
                "grid_energy_per_day_kwh": self.grid_energy_per_day_kwh,
                "peak_gearbox_torque_Nm": self.peak_gearbox_torque_Nm,
                "goodman_loading": self.goodman_loading, "fillage": self.fillage,
                "runtime_fraction": self.runtime_fraction, "cost_per_year": self.cost_per_year,
                "drive": self.drive, "front_end": self.front_end, "notes": list(self.notes)}


@dataclass
class EnergyAdvice:
    """Result of :func:`advise`.

    Attributes
    ----------
    well : str
    objective : "held" (production held within ``production_tolerance``) or "max"
    today : Option
    levers : dict            lever name -> best admissible Option of that lever (or today's)
    options : list of Option every option simulated
    joint : Option           the joint optimum (never worse than the best single lever)
    recommended : Option     what to do (``today`` when nothing is worth it)
    brute_force : dict       coarse-grid check of the joint optimum: ``best`` (Option),
                             ``gap_percent`` (joint vs grid best, positive: the grid is better),
                             ``n_runs``
    gearbox_rating_Nm : float  the peak-torque limit used [Nm]
    rating_given : bool      False: today's peak torque stood in for the unknown rating
    price_per_kwh : float
    production_tolerance : float
    n_simulations : int
    notes : list of str
    """

    well: str
    objective: str
    today: Option
    levers: dict
    options: list
    joint: Option
    recommended: Option
    brute_force: dict
    gearbox_rating_Nm: float
    rating_given: bool
    price_per_kwh: float
    production_tolerance: float
    min_saving_percent: float
    n_simulations: int
    notes: list = field(default_factory=list)

    def recommended_params(self):
        """The :class:`~rodpump.simulator.well.WellParams` to run the recommendation
        (pump-off control: the pumping part; its set point and idle share are in
        ``recommended.settings``)."""
        return self.recommended.params

    def table(self) -> list[dict]:
        rows = [dict(self.today.to_dict(), saving_percent=0.0)]
        for o in [self.levers[k] for k in self.levers] + [self.joint]:
            rows.append(dict(o.to_dict(), saving_percent=o.saving_percent(self.today)))
        return rows

    def to_dict(self) -> dict:
        return {"well": self.well, "objective": self.objective,
                "today": self.today.to_dict(),
                "levers": {k: dict(v.to_dict(), saving_percent=v.saving_percent(self.today))
                           for k, v in self.levers.items()},
                "joint": dict(self.joint.to_dict(),
                              saving_percent=self.joint.saving_percent(self.today)),
                "recommended": dict(self.recommended.to_dict(),
                                    saving_percent=self.recommended.saving_percent(self.today)),
                "brute_force": {"best": self.brute_force["best"].to_dict(),
                                "gap_percent": self.brute_force["gap_percent"],
                                "n_runs": self.brute_force["n_runs"]},
                "gearbox_rating_Nm": self.gearbox_rating_Nm, "rating_given": self.rating_given,
                "price_per_kwh": self.price_per_kwh,
                "production_tolerance": self.production_tolerance,
                "min_saving_percent": self.min_saving_percent,
                "n_simulations": self.n_simulations, "notes": list(self.notes),
                "options": [o.to_dict() for o in self.options]}

    def __repr__(self) -> str:
        r = self.recommended
        s = r.saving_percent(self.today)
        return (f"EnergyAdvice({self.well!r}: today {self.today.kwh_per_m3 or float('nan'):.3f} "
                f"kWh/m3 at {self.today.m3_per_day:.1f} m3/d; recommended {r.name!r}"
                f"{'' if s is None else f' ({s:+.1f} %)'})")


# --------------------------------------------------------------------------------------
# one option = one kernel run (plus the drive's losses)

def _top_goodman(p, r) -> float:
    """Top-rod peak stress over the API RP 11BR allowable (grade D, service factor 1) [-]."""
    from rodpump.analysis.rods import goodman_allowable_Pa

    d = p.rods.tapers[0].diameter_m
    A = math.pi * d * d / 4.0
    s_max = r.summary.pprl_N / A
    s_min = max(r.summary.mprl_N, 0.0) / A
    return float(s_max / goodman_allowable_Pa(s_min, GRADE_D_TENSILE_PA, 1.0))


def _grid_energy_per_cycle(r, drive: str, front_end: str) -> tuple[float, tuple]:
    """Energy drawn from the grid per cycle [J] for the simulated cycle ``r``.

    Direct on line: the motor's electrical energy (regeneration returns to the grid).
    Converter: motor power plus the inverter's conduction and switching losses
    (:func:`rodpump.drive.losses.bridge_loss`), then the front end: a diode rectifier
    draws only the positive DC power (the regenerated part is burnt in the braking
    resistor), an active rectifier returns it, less its line-filter loss
    (:func:`rodpump.drive.rectifier.simulate_rectifier_averaged`).
    """
    if drive == "dol":
        return float(r.summary.energy_per_cycle_J), ()
    from rodpump.drive.losses import ConverterLossParams, bridge_loss
    from rodpump.drive.rectifier import diode_front_end, simulate_rectifier_averaged

    c = r.last_cycle
    t = np.asarray(c["t_s"], dtype=float)
    t = t - t[0]
    I = np.asarray(c["stator_current_rms_A"], dtype=float)
    U = np.asarray(c["phase_voltage_rms_V"], dtype=float)
    P = np.asarray(c["motor_active_power_W"], dtype=float)
    cp = ConverterLossParams()
    S = 3.0 * U * I
    cos_phi = np.divide(P, S, out=np.zeros_like(P), where=S > 1e-9)
    m = math.sqrt(2.0) * U / (0.5 * cp.u_dc_V)
    loss = bridge_loss(math.sqrt(2.0) * I, m, cos_phi, cp)["total_W"]
    p_dc = P + loss
    if front_end == "diode":
        g = diode_front_end(t, p_dc)
        note = (f"diode front end: {g.braking_J / 1e3:.2f} kJ/cycle of regenerated energy "
                "burnt in the braking resistor",)
        return float(g.grid_J), note
    rr = simulate_rectifier_averaged(t, p_dc)
    return float(rr.energy_grid_J), ()


def evaluate(p, *, name: str = "today", lever: str = "today", settings: dict | None = None,
             drive: str | None = None, front_end: str = "active", price_per_kwh: float = 0.1,
             result=None, n_elements: int | None = None) -> Option:
    """Simulate ``p`` to its periodic steady state and rate it as an :class:`Option`.

    Parameters
    ----------
    p : WellParams
    drive : {"dol", "vf", "vector"} or None
        What feeds the motor; None: read it from ``p.supply.kind`` ("grid" is "dol").
    front_end : {"diode", "active"}
        The converter's rectifier (ignored direct on line).
    price_per_kwh : float
        Energy price [currency/kWh].
    result : SimulationResult, optional
        An existing run of ``p`` (skips the simulation).
    """
    from rodpump.simulator.simulation import simulate

    if drive is None:
        drive = {"grid": "dol"}.get(p.supply.kind, p.supply.kind)
    if drive not in DRIVES:
        raise ParameterError(f"drive = {drive!r} must be one of {', '.join(DRIVES)}")
    if front_end not in FRONT_ENDS:
        raise ParameterError(f"front_end = {front_end!r} must be one of {', '.join(FRONT_ENDS)}")
    r = result if result is not None else simulate(p, n_elements=n_elements)
    s = r.summary
    E, notes = _grid_energy_per_cycle(r, drive, front_end)
    cycles_per_day = 1440.0 * s.spm
    kwh_day = E * cycles_per_day / 3.6e6
    kwh_m3 = (E / s.volume_per_cycle_m3 / 3.6e6) if s.producing and s.volume_per_cycle_m3 > 0 \
        else None
    notes = tuple(notes) + tuple(n for n in s.notes)
    if not r.converged:
        notes += ("the run did not reach a periodic steady state within its cycle cap",)
    R_bal = float("nan")
    if p.masses.counterweight_mass_kg > 0:
        from rodpump.energy.counterbalance import balance_figures

        R_bal = balance_figures(r).gibbs_max_moment_Nm / (G * p.masses.counterweight_mass_kg)
    return Option(name=name, lever=lever, settings=dict(settings or {}), spm=s.spm,
                  m3_per_day=s.volume_per_day_m3 if s.producing else 0.0, kwh_per_m3=kwh_m3,
                  grid_energy_per_day_kwh=kwh_day, peak_gearbox_torque_Nm=s.peak_gearbox_torque_Nm,
                  goodman_loading=_top_goodman(p, r), fillage=s.fillage, runtime_fraction=1.0,
                  cost_per_year=kwh_day * 365.0 * price_per_kwh,
                  drive=drive, front_end=front_end if drive != "dol" else "-", params=p,
                  notes=notes, balance_radius_m=R_bal)


# --------------------------------------------------------------------------------------
# the levers

def _with_spm_factor(p, k: float, drive: str):
    """``p`` pumping ``k`` times as fast: a converter's frequency (V/f keeps its volts per
    hertz) or, direct on line, the motor sheave's pitch diameter."""
    if drive == "dol":
        tr = p.transmission
        return replace(p, transmission=replace(tr, motor_sheave_diameter_m=tr.motor_sheave_diameter_m * k)), \
            {"transmission.motor_sheave_diameter_m": tr.motor_sheave_diameter_m * k}
    sp = p.supply
    f = sp.frequency_Hz * k
    if sp.kind == "vector":
        spm0 = sp.spm
        new = replace(sp, frequency_Hz=f, line_voltage_V=sp.line_voltage_V * min(k, 1.0),
                      spm=None if spm0 is None else spm0 * k,
                      max_line_voltage_V=sp.max_line_voltage_V or sp.line_voltage_V)
    else:
        new = replace(sp, frequency_Hz=f, line_voltage_V=sp.line_voltage_V * k,
                      max_line_voltage_V=sp.max_line_voltage_V or sp.line_voltage_V)
    return replace(p, supply=new), {"supply.frequency_Hz": f,
                                    "supply.line_voltage_V": new.line_voltage_V}


def _with_drive(p, drive: str):
    """``p`` fed by ``drive`` at the same mean frequency (and so the same SPM)."""
    sp = p.supply
    if drive == "dol":
        return replace(p, supply=replace(sp, kind="grid", speed_variation=0.0, spm=None,
                                         flux_schedule=None, speed_profile=None))
    if drive == "vf":
        return replace(p, supply=replace(sp, kind="vf", flux_schedule=None, spm=None))
    return replace(p, supply=replace(sp, kind="vector", speed_variation=0.0, flux_schedule=None,
                                     speed_profile=None))


def _admissible(o: Option, today: Option, objective: str, tol: float, rating: float,
                goodman_limit: float) -> tuple[bool, str]:
    if o.kwh_per_m3 is None:
        return False, "does not produce"
    if objective == "held" and o.m3_per_day < (1.0 - tol) * today.m3_per_day:
        return False, (f"production {o.m3_per_day:.2f} m3/d below the held "
                       f"{(1 - tol) * today.m3_per_day:.2f} m3/d")
    if o.peak_gearbox_torque_Nm > rating * 1.0001:
        return False, (f"peak gearbox torque {o.peak_gearbox_torque_Nm / 1e3:.1f} kNm above the "
                       f"limit {rating / 1e3:.1f} kNm")
    if o.goodman_loading > max(goodman_limit, today.goodman_loading):
        return False, f"top-rod Goodman loading {100 * o.goodman_loading:.0f} %"
    return True, ""


def _score(o: Option, objective: str) -> float:
    """Lower is better: energy per volume at held production; at maximum production the
    production first (to 0.1 %), then the energy."""
    if o.kwh_per_m3 is None:
        return math.inf
    if objective == "max":
        return -round(o.m3_per_day, 3) * 1e6 + o.kwh_per_m3
    return o.kwh_per_m3


def pump_off_cycle(h_m, q_in_m3s, q_p_m3s, P_W, A_m2: float, h_lo_m: float, h_hi_m: float,
                   n: int = 201) -> dict | None:
    """One pump-off control cycle between the stop level ``h_lo`` and the restart level
    ``h_hi`` (annulus mass balance; quasi-steady pumping).

    Parameters
    ----------
    h_m : array  submergences [m] at which the rates below are known (increasing)
    q_in_m3s : array  reservoir inflow at ``h`` [m^3/s] (Eqs. (1.26)/(1.27))
    q_p_m3s : array  pump rate while pumping at held ``h`` [m^3/s]
    P_W : array  grid power while pumping at ``h`` [W]
    A_m2 : float  annulus area (casing inside minus tubing outside) [m^2]
    h_lo_m, h_hi_m : float  stop and restart submergences [m]

    Returns
    -------
    dict with ``idle_s`` (``int A dh / q_in``), ``pumping_s`` (``int A dh / (q_p - q_in)``),
    ``volume_m3`` (pumped per control cycle, ``int A q_p dh / (q_p - q_in)``) and
    ``energy_J`` (``int A P dh / (q_p - q_in)``); None if the pump cannot draw the level
    down (``q_p <= q_in`` somewhere in ``[h_lo, h_hi]``).
    """
    grid = np.linspace(h_lo_m, h_hi_m, n)
    qi = np.interp(grid, h_m, q_in_m3s)
    qp = np.interp(grid, h_m, q_p_m3s)
    Pw = np.interp(grid, h_m, P_W)
    if np.any(qp - qi <= 0) or np.any(qi <= 0):
        return None
    return {"idle_s": float(np.trapezoid(A_m2 / qi, grid)),
            "pumping_s": float(np.trapezoid(A_m2 / (qp - qi), grid)),
            "volume_m3": float(np.trapezoid(A_m2 * qp / (qp - qi), grid)),
            "energy_J": float(np.trapezoid(A_m2 * Pw / (qp - qi), grid))}


def restart_energy_J(p, drive: str = "dol") -> float:
    """Grid energy of one restart of the unit after an idle period [J].

    The rotating parts (rotor, sheaves, gearbox, and the crank, counterweights, beam and top
    rod mass through the linkage, Eq. (1.17), averaged over a crank revolution) reach the
    running speed ``w_s`` from rest and are stopped again at the next pump-off:
    ``E_kin = J_eq w_s^2 / 2`` with ``J_eq = J_rotor + J_motor_side + J_reduced +
    mean(J_u)/u_r^2``.  Started direct on line, an induction motor also dissipates
    ``E_kin`` in the rotor and ``E_kin R_s/R_r`` in the stator while it accelerates (the
    closed form of a start against inertia), so ``E = E_kin (2 + R_s/R_r)``; a converter
    ramps the frequency and its start costs about ``E_kin`` (the value used).
    """
    from rodpump.simulator.pumping_unit import unit_state
    from rodpump.simulator.well import build_model

    M, info = build_model(p)
    phis = np.linspace(0.0, 2.0 * math.pi, 73)[:-1]
    J_u = float(np.mean([unit_state(ph, M.geom, M.masses, M.rods.m_top)[3] for ph in phis]))
    J_eq = M.well.J_const + J_u / info.u_r ** 2
    w_s = 2.0 * math.pi * p.supply.frequency_Hz / M.motor.z_p
    e_kin = 0.5 * J_eq * w_s * w_s
    return float(e_kin * ((2.0 + M.motor.R_s / M.motor.R_r) if drive == "dol" else 1.0))


def pump_off_control(p, today: Option, *, drive: str, front_end: str, price_per_kwh: float,
                     submergence_m: float = 0.0, set_points=(0.6, 0.7, 0.8, 0.9),
                     rises_m=(5.0, 10.0, 20.0, 40.0), n_levels: int = 9,
                     n_elements: int | None = None, sim=None) -> list[Option]:
    """Pump-off control at today's speed: pump until the fillage falls to the set point,
    idle while the level recovers, repeat.

    Quasi-steady model built on kernel runs: the well is simulated at ``n_levels`` held
    submergences ``h`` (``reservoir.submergence_m``) between the pumped-off level and the
    level where the pump fills, giving the delivered rate ``q_p(h)`` [m^3/s], the grid power
    and the fillage ``f(h)``.  The annulus of area ``A`` (casing inside minus tubing
    outside) fills at the reservoir's inflow ``q_in(h)`` (Eq. (1.26) or (1.27)):
    ``A dh/dt = q_in(h) - q_p(h)`` pumping, ``A dh/dt = q_in(h)`` idle.  For a set point
    ``f_s`` (``set_points``) the controller stops at ``h_lo`` (``f(h_lo) = f_s``) and
    restarts after an idle time that lets the level rise to ``h_hi = h_lo + rise``
    (``rises_m`` [m]); production per control cycle is the inflow
    over it.  Each control cycle is charged one restart (:func:`restart_energy_J`); the
    rod string's own transient over the first strokes after a restart is not simulated (the
    strokes are taken at the periodic state of the held level).
    """
    from rodpump.simulator.reservoir import bottomhole_pressure, inflow_rate

    sim = sim or (lambda q: evaluate(q, drive=drive, front_end=front_end,
                                     price_per_kwh=price_per_kwh, n_elements=n_elements))
    if today.fillage > 0.95:
        return []
    rp = p.reservoir
    rho = p.fluid.density_kgm3
    D = p.wellbore.pump_depth_m
    nt = rp.to_nt(rho, p.wellbore.tubing_outer_diameter_m, D)
    A = nt.A_ann
    # held levels from today's up to where the pump fills
    hs, q_p, P, fill, Tq, Gd = [], [], [], [], [], []
    h_hi_max = min(D - 50.0, 400.0)
    h0 = max(submergence_m, 0.5)
    levels = [h for h in h0 + np.array([0.0, 2.5, 5.0, 10.0, 20.0, 45.0, 90.0, 180.0, 360.0])
              if h <= h_hi_max][:n_levels]
    for h in levels:
        q = replace(p, reservoir=replace(rp, submergence_m=float(h), initial_submergence_m=None))
        o = sim(q)
        hs.append(float(h))
        q_p.append(o.m3_per_day / 86400.0)
        P.append(o.grid_energy_per_day_kwh * 3.6e6 / 86400.0)
        fill.append(o.fillage)
        Tq.append(o.peak_gearbox_torque_Nm)
        Gd.append(o.goodman_loading)
        if o.fillage > 0.98 and h - hs[0] >= max(rises_m) + 5.0:
            break  # the pump fills at every level the control cycles reach
    hs, q_p, P, fill, Tq, Gd = map(np.asarray, (hs, q_p, P, fill, Tq, Gd))
    if hs.size < 2:
        return []
    q_in = np.array([float(inflow_rate(bottomhole_pressure(h, nt), nt)) for h in hs])
    E_restart = restart_energy_J(p, drive)
    out = []
    for f_s in set_points:
        if not fill[0] < f_s < fill[-1]:
            continue
        h_lo = float(np.interp(f_s, fill, hs))
        for rise in rises_m:
            h_hi = h_lo + rise
            if h_hi > hs[-1]:
                break
            c = pump_off_cycle(hs, q_in, q_p, P, A, h_lo, h_hi)
            if c is None:
                continue  # the pump cannot draw the level down to the set point
            t_idle, t_pump, V = c["idle_s"], c["pumping_s"], c["volume_m3"]
            E = c["energy_J"] + E_restart
            grid = np.linspace(h_lo, h_hi, 41)
            inside = (hs >= h_lo - 1e-9) & (hs <= h_hi + 1e-9)
            T_peak = float(max(np.interp([h_lo, h_hi], hs, Tq).max(), Tq[inside].max(initial=0)))
            G_peak = float(max(np.interp([h_lo, h_hi], hs, Gd).max(), Gd[inside].max(initial=0)))
            T = t_idle + t_pump
            m3_day = V / T * 86400.0
            kwh_day = E / T * 86400.0 / 3.6e6
            run = t_pump / T
            out.append(Option(
                name=(f"pump-off control: stop at fillage {f_s:.2f}, idle {t_idle / 60:.0f} min "
                      f"(runs {100 * run:.0f} % of the day, {86400.0 / T:.0f} cycles/d)"),
                lever="pump-off",
                settings={"fillage_set_point": f_s, "idle_time_s": float(t_idle),
                          "pumping_time_s": float(t_pump), "idle_fraction": float(1 - run),
                          "cycles_per_day": float(86400.0 / T),
                          "restart_energy_J": E_restart},
                spm=today.spm, m3_per_day=float(m3_day), kwh_per_m3=float(E / V / 3.6e6),
                grid_energy_per_day_kwh=float(kwh_day),
                peak_gearbox_torque_Nm=T_peak, goodman_loading=G_peak,
                fillage=float(np.mean(np.interp(grid, hs, fill))), runtime_fraction=float(run),
                cost_per_year=float(kwh_day * 365 * price_per_kwh), drive=today.drive,
                front_end=today.front_end, params=p,
                notes=(f"assembled from kernel runs at held fluid levels and the annulus mass "
                       f"balance; {86400.0 / T:.0f} control cycles per day, each charged one "
                       f"restart ({E_restart / 1e3:.1f} kJ)",)))
    return out


#: the operating levers :func:`advise` studies (``levers``, ``--levers``), in its order
LEVERS = ("spm", "pump-off", "stroke", "counterweight", "drive", "flux", "speed-profile")


def advise(p, *, objective: str = "held", production_tolerance: float = 0.02,
           gearbox_rating_Nm: float | None = None, price_per_kwh: float = 0.10,
           min_saving_percent: float = MIN_SAVING_PERCENT, goodman_limit: float = 1.0,
           spm_factors=(0.45, 0.5, 0.55, 0.65, 0.75, 0.85, 1.0, 1.1),
           stroke_factors=(0.72, 0.86, 1.16), levers=None,
           front_end: str = "active", n_elements: int | None = None,
           progress=None) -> EnergyAdvice:
    """Search the operating choices of the well ``p`` and recommend the best.

    Parameters
    ----------
    p : WellParams
        The well as it runs today.
    objective : {"held", "max"}
        "held": least energy per volume with the daily production held within
        ``production_tolerance`` of today's; "max": the most production, then the least
        energy per volume.
    production_tolerance : float
        Allowed production loss at held production, in [0, 0.2] [-].
    gearbox_rating_Nm : float, optional
        Gear reducer rating [Nm]; options above it are refused.  Not given: today's peak
        torque is the limit (nothing is recommended that loads the gearbox more than today).
    price_per_kwh : float
        Energy price [currency/kWh], in [0, 100].
    min_saving_percent : float
        Below this saving of energy per volume a lever is "not worth it" [%], in [0, 50].
    goodman_limit : float
        Largest admissible top-rod Goodman loading [-] (or today's, if higher), in (0, 2].
    spm_factors : sequence of float
        Pumping speeds tried, as multiples of today's, each in [0.2, 1.5].
    stroke_factors : sequence of float
        The unit's other crank holes, as crank radii in multiples of today's, each in
        [0.5, 1.5] (default: an API crank's three holes around today's; a longer one only
        applies if the crank has it).
    levers : sequence of str, optional
        Subset of "spm", "pump-off", "stroke", "counterweight", "drive", "flux",
        "speed-profile" (default all).
    front_end : {"active", "diode"}
        The front end of a converter the well has or would get.

    Returns
    -------
    EnergyAdvice
    """
    all_levers = LEVERS
    if objective not in ("held", "max"):
        raise ParameterError(f"objective = {objective!r} must be 'held' or 'max'")
    tol = check_range("production_tolerance", production_tolerance, 0.0, 0.2)
    price = check_range("price_per_kwh", price_per_kwh, 0.0, 100.0)
    thr = check_range("min_saving_percent", min_saving_percent, 0.0, 50.0, unit="%")
    gl = check_range("goodman_limit", goodman_limit, 0.0, 2.0, lo_open=True)
    if front_end not in FRONT_ENDS:
        raise ParameterError(f"front_end = {front_end!r} must be one of {', '.join(FRONT_ENDS)}")
    factors = sorted({float(check_range("spm_factors", k, 0.2, 1.5)) for k in spm_factors} | {1.0})
    holes = sorted({float(check_range("stroke_factors", x, 0.5, 1.5)) for x in stroke_factors}
                   - {1.0})
    levers = tuple(all_levers if levers is None else levers)
    for lv in levers:
        if lv not in all_levers:
            raise ParameterError(f"levers: {lv!r} is not one of {', '.join(all_levers)}")
    if gearbox_rating_Nm is not None:
        check_range("gearbox_rating_Nm", gearbox_rating_Nm, 1.0, 1e7, unit="Nm")
    drive0 = {"grid": "dol"}.get(p.supply.kind, p.supply.kind)
    fe0 = front_end
    count = [0]
    cache: dict = {}

    def sim(q, **kw):
        key = (repr(q), kw.get("drive"), kw.get("front_end"))
        if key in cache:
            c = cache[key]
            return replace(c, name=kw.get("name", c.name), lever=kw.get("lever", c.lever),
                           settings=dict(kw.get("settings", c.settings)))
        count[0] += 1
        o = evaluate(q, price_per_kwh=price, n_elements=n_elements, **kw)
        if progress:
            progress(f"{count[0]:3d} {kw.get('name', '')}: "
                     f"{'-' if o.kwh_per_m3 is None else f'{o.kwh_per_m3:.3f}'} kWh/m3, "
                     f"{o.m3_per_day:.2f} m3/d")
        cache[key] = o
        return o

    from rodpump.simulator.simulation import simulate

    r0 = simulate(p, n_elements=n_elements)
    count[0] += 1
    today = evaluate(p, name="today", lever="today", drive=drive0, front_end=fe0,
                     price_per_kwh=price, result=r0)
    cache[(repr(p), drive0, fe0)] = today
    rating = float(gearbox_rating_Nm) if gearbox_rating_Nm is not None else \
        today.peak_gearbox_torque_Nm
    notes = []
    if today.kwh_per_m3 is None:
        raise ParameterError(f"{p.name}: the well does not produce as given (less than 0.1 % of "
                             "the pump displacement delivered); nothing to advise on energy per "
                             "volume")
    if gearbox_rating_Nm is None:
        notes.append(f"no gearbox rating given: today's peak torque {rating / 1e3:.1f} kNm is the "
                     "limit")
    options: list[Option] = []

    def ok(o):
        good, why = _admissible(o, today, objective, tol, rating, gl)
        return good

    def best_of(cands):
        c = [o for o in cands if ok(o)]
        return min(c, key=lambda o: _score(o, objective)) if c else None

    def worth(o):
        if o is None:
            return False
        if objective == "max":
            return o.m3_per_day > today.m3_per_day * 1.005 or (
                (o.saving_percent(today) or 0) >= thr and o.m3_per_day >= today.m3_per_day * (1 - tol))
        return (o.saving_percent(today) or 0.0) >= thr

    def spm_options(base, drive, fe, tag=""):
        out = []
        for k in factors:
            q, st = _with_spm_factor(base, k, drive)
            try:
                o = sim(q, name=f"{tag}SPM x{k:.2f}", lever="spm", drive=drive, front_end=fe,
                        settings=st)
            except ParameterError:
                continue
            out.append(replace(o, name=f"{tag}pump at {o.spm:.2f} SPM "
                                       f"({'motor sheave' if drive == 'dol' else 'frequency'})"))
        return out

    levers_best: dict[str, Option] = {}
    # 1. pumping speed
    if "spm" in levers:
        sp = spm_options(p, drive0, fe0)
        options += sp
        b = best_of(sp)
        levers_best["spm"] = b if worth(b) else today
    # 2. pump-off control
    if "pump-off" in levers and objective == "held":
        po = pump_off_control(p, today, drive=drive0, front_end=fe0, price_per_kwh=price,
                              submergence_m=r0.summary.submergence_m, n_elements=n_elements,
                              sim=lambda q: sim(q, name="held level", drive=drive0, front_end=fe0))
        options += po
        b = best_of(po)
        levers_best["pump-off"] = b if worth(b) else today
    # 2b. stroke length (crank hole), the speed set to hold the production
    if "stroke" in levers and holes:
        b = levers_best.get("spm")
        k_spm = 1.0 if b is None or b is today else b.spm / today.spm
        target = today.m3_per_day if objective == "held" else max(
            today.m3_per_day, (b or today).m3_per_day)
        so = _stroke_options(p, sim, drive0, fe0, k_spm, target, holes)
        options += so
        b = best_of(so)
        levers_best["stroke"] = b if worth(b) else today
    # 3. counterweight
    if "counterweight" in levers and p.masses.counterweight_mass_kg > 0:
        cw = _counterweight_options(p, sim, drive0, fe0)
        options += cw
        b = best_of(cw)
        levers_best["counterweight"] = b if worth(b) else today
    # 4. drive
    drive_opts = []
    if "drive" in levers:
        for d in DRIVES:
            for fe in (FRONT_ENDS if d != "dol" else ("active",)):
                if d == drive0 and (d == "dol" or fe == fe0):
                    continue
                q = _with_drive(p, d)
                try:
                    o = sim(q, name=f"drive {d}", lever="drive", drive=d, front_end=fe,
                            settings={"supply.kind": {"dol": "grid"}.get(d, d)})
                except ParameterError:
                    continue
                drive_opts.append(replace(o, name=_drive_name(d, fe)))
        options += drive_opts
        b = best_of(drive_opts)
        levers_best["drive"] = b if worth(b) else today
    # 5. flux trajectory of the vector drive
    if "flux" in levers:
        fo = _flux_option(p, sim, fe0, price, n_elements)
        if fo is not None:
            options.append(fo)
            levers_best["flux"] = fo if (ok(fo) and worth(fo)) else today
    # 6. in-stroke speed profile on a V/f converter (slower upstroke, faster downstroke at
    # the same cycle time), each with the counterweight rebalanced to its Gibbs radius
    if "speed-profile" in levers:
        sp_opts = _speed_profile_options(
            p, sim, fe0, lambda o: _score(o, objective) if ok(o) else math.inf)
        options += sp_opts
        b = best_of(sp_opts)
        levers_best["speed-profile"] = b if worth(b) else today

    # joint optimum: today's drive and the best other drive; at every speed the
    # counterweight is also rebalanced to Gibbs' radius of that speed (Eq. (3.7))
    drive_set = [(drive0, fe0)]
    if drive_opts:
        bd = min(drive_opts, key=lambda o: _score(o, objective))
        drive_set.append((bd.drive, bd.front_end))
    joint_cands = []
    R0 = p.masses.counterweight_radius_m
    for d, fe in drive_set:
        base = p if (d, fe) == (drive0, fe0) else _with_drive(p, d)
        dset = {} if d == drive0 else {"supply.kind": {"dol": "grid"}.get(d, d)}
        ks = factors if "spm" in levers else [1.0]
        for k in ks:
            q, st = _with_spm_factor(base, k, d)
            try:
                o = sim(q, name=f"{_drive_name(d, fe)}, SPM x{k:.2f}", lever="joint", drive=d,
                        front_end=fe, settings={**dset, **st})
            except ParameterError:
                continue
            joint_cands.append(replace(o, name=f"{_drive_name(d, fe)}, {o.spm:.2f} SPM"))
            R = o.balance_radius_m
            if ("counterweight" in levers and R0 > 0 and math.isfinite(R)
                    and 0.2 * R0 < R < 3.0 * R0 and abs(R - R0) > 0.01 * R0):
                from rodpump.energy.counterbalance import _with_radius

                try:
                    o2 = sim(_with_radius(q, R), name=f"{_drive_name(d, fe)}, SPM x{k:.2f}, "
                             f"counterweight {R:.3f} m", lever="joint", drive=d, front_end=fe,
                             settings={**dset, **st, "masses.counterweight_radius_m": R})
                except ParameterError:
                    continue
                joint_cands.append(replace(o2, name=f"{_drive_name(d, fe)}, {o2.spm:.2f} SPM, "
                                                     f"counterweight at {R:.3f} m (now {R0:.3f} m)"))
    # the best crank hole with the other drive, the counterweight as rebalanced there
    bs = levers_best.get("stroke")
    if bs is not None and bs is not today:
        for d, fe in drive_set[1:]:
            st = {k: v for k, v in bs.settings.items() if not k.startswith("transmission.")
                  and not k.startswith("supply.")}
            k = bs.spm / today.spm
            try:
                q, st2 = _with_spm_factor(replace(_with_drive(p, d), geometry=bs.params.geometry,
                                                  masses=bs.params.masses), k, d)
                o = sim(q, name=f"{_drive_name(d, fe)}, {bs.name}", lever="joint", drive=d,
                        front_end=fe, settings={**st, **st2, "supply.kind":
                                                {"dol": "grid"}.get(d, d)})
            except ParameterError:
                continue
            joint_cands.append(replace(o, name=f"{_drive_name(d, fe)}, {bs.name}"))
    options += joint_cands
    singles = [o for o in levers_best.values() if o is not today]
    joint = best_of(joint_cands + singles) or today
    joint = replace(joint, lever="joint", name=f"joint: {joint.name}")
    # brute force on a coarse grid: speed x counterweight radius, the joint's drive
    bf = _brute_force(p, sim, joint, factors, ok, objective, levers)
    if not worth(joint):
        joint_rec = today
        notes.append(f"no lever saves {thr:g} % of energy per volume within the limits: "
                     "leave the well as it is")
    else:
        joint_rec = joint
    return EnergyAdvice(well=p.name, objective=objective,
                        today=today, levers=levers_best, options=options,
                        joint=joint, recommended=joint_rec, brute_force=bf,
                        gearbox_rating_Nm=rating, rating_given=gearbox_rating_Nm is not None,
                        price_per_kwh=price, production_tolerance=tol, min_saving_percent=thr,
                        n_simulations=count[0], notes=notes)


def _speed_profile_options(p, sim, fe, rank, k_screen=0.2, k_refine=(0.1, 0.3)) -> list[Option]:
    """In-stroke speed profiles on a V/f converter at today's cycle time: every shape of
    :data:`rodpump.energy.speed.SHAPES` in both directions at ``k_screen``, then the best
    shape and direction at ``k_refine``; each as is and with the counterweight rebalanced to
    Gibbs' radius (3.7) of that profile.  ``rank(option)`` orders the options (lower is
    better, inf: not admissible)."""
    from rodpump.energy.counterbalance import _with_radius
    from rodpump.energy.speed import SHAPES, profile_shape

    g = p.geometry.to_nt()
    u = ((g.phi_top - g.phi_bottom) % (2.0 * math.pi)) / (2.0 * math.pi)
    u = min(max(u, 0.31), 0.69)
    R0 = p.masses.counterweight_radius_m
    base = _with_drive(p, "vf")

    def one(shape, d, k):
        prof = profile_shape(shape, k, d, up_fraction=u)
        q = replace(base, supply=replace(base.supply, speed_variation=0.0, speed_profile=prof))
        what = SHAPES[shape][0 if d > 0 else 1]
        st = {"supply.kind": "vf", "speed_profile_shape": shape, "speed_profile_direction": d,
              "speed_profile_k": float(k)}
        res = []
        try:
            o = sim(q, name=f"speed profile {shape} {d:+d} k={k:g}", lever="speed-profile",
                    drive="vf", front_end=fe, settings=st)
        except ParameterError:
            return res
        res.append(replace(o, name=f"V/f speed profile '{shape}' k = {k:g} ({what}), "
                                   f"{fe} front end"))
        R = o.balance_radius_m
        if R0 > 0 and math.isfinite(R) and 0.2 * R0 < R < 3.0 * R0 and abs(R - R0) > 0.01 * R0:
            try:
                o2 = sim(_with_radius(q, R), name=f"speed profile {shape} {d:+d} k={k:g}, "
                         f"R={R:.3f}", lever="speed-profile", drive="vf", front_end=fe,
                         settings={**st, "masses.counterweight_radius_m": R})
            except ParameterError:
                return res
            res.append(replace(o2, name=f"V/f speed profile '{shape}' k = {k:g} ({what}), "
                                        f"counterweight at {R:.3f} m (now {R0:.3f} m), "
                                        f"{fe} front end"))
        return res

    out = []
    for shape in SHAPES:
        for d in (1, -1):
            out += one(shape, d, k_screen)
    if not out:
        return out
    best = min(out, key=rank)
    for k in k_refine:
        out += one(best.settings["speed_profile_shape"], best.settings["speed_profile_direction"], k)
    return out


def _stroke_options(p, sim, drive, fe, spm_factor, target_m3_day, holes) -> list[Option]:
    """The unit's other crank holes: the crank radius ``x`` today's (a shorter or longer
    stroke), the pumping speed set to hold ``target_m3_day`` (first ``spm_factor`` x the
    stroke ratio, then one correction by the simulated production ratio), and the
    counterweight rebalanced to Gibbs' radius (3.7) of that run."""
    from rodpump.energy.counterbalance import _with_radius

    R0 = p.masses.counterweight_radius_m
    S0 = p.geometry.stroke_m
    out = []
    for x in holes:
        try:
            g1 = replace(p.geometry, crank_radius_m=p.geometry.crank_radius_m * float(x))
        except ParameterError:
            continue  # the linkage does not assemble with this crank radius
        q0 = replace(p, geometry=g1)
        S1 = g1.stroke_m
        k = spm_factor * S0 / S1
        tag = f"crank hole: stroke {S1:.2f} m (now {S0:.2f} m), crank radius {g1.crank_radius_m:.3f} m"
        o = None
        prev = None
        for _ in range(3):
            if not 0.2 <= k <= 1.5:
                break
            q, st = _with_spm_factor(q0, k, drive)
            st = {"geometry.crank_radius_m": g1.crank_radius_m, **st}
            try:
                o = sim(q, name=f"{tag}, SPM x{k:.3f}", lever="stroke", drive=drive,
                        front_end=fe, settings=st)
            except ParameterError:
                o = None
                break
            out.append(replace(o, name=f"{tag}, {o.spm:.2f} SPM"))
            if o.m3_per_day >= 0.995 * target_m3_day or o.m3_per_day <= 0:
                break
            k_new = k * min(target_m3_day / o.m3_per_day, 1.5) * 1.005
            if prev is not None and o.m3_per_day > prev[1] * 1.001:
                # secant on the production over the speed factor
                slope = (o.m3_per_day - prev[1]) / (k - prev[0])
                k_new = k + 1.005 * (target_m3_day - o.m3_per_day) / slope
                k_new = min(max(k_new, k), 1.5 * k)
            prev = (k, o.m3_per_day)
            k = k_new
        if o is None:
            continue
        R = o.balance_radius_m
        if R0 > 0 and math.isfinite(R) and 0.2 * R0 < R < 3.0 * R0 and abs(R - R0) > 0.01 * R0:
            try:
                o2 = sim(_with_radius(o.params, R), name=f"{tag}, R={R:.3f}", lever="stroke",
                         drive=drive, front_end=fe,
                         settings={**o.settings, "masses.counterweight_radius_m": R})
            except ParameterError:
                continue
            out.append(replace(o2, name=f"{tag}, {o2.spm:.2f} SPM, counterweight at {R:.3f} m "
                                        f"(now {R0:.3f} m)"))
    return out


def _drive_name(d, fe):
    return {"dol": "direct on line", "vf": f"V/f converter, {fe} front end",
            "vector": f"vector control, {fe} front end"}[d]


def _counterweight_options(p, sim, drive, fe, tag="", span=0.3, n=5) -> list[Option]:
    """Counterweight radii around Gibbs' balance radius (3.7) and the present one."""
    from rodpump.energy.counterbalance import _with_radius

    R0 = p.masses.counterweight_radius_m
    radii = sorted({round(R0 * (1 + s), 4) for s in np.linspace(-span, span, n)} - {round(R0, 4)})
    out = []
    for R in radii:
        if R <= 0:
            continue
        q = _with_radius(p, R)
        try:
            o = sim(q, name=f"{tag}counterweight {R:.3f} m", lever="counterweight", drive=drive,
                    front_end=fe, settings={"masses.counterweight_radius_m": R})
        except ParameterError:
            continue
        out.append(replace(o, name=f"{tag}counterweight at {R:.3f} m (now {R0:.3f} m)",
                           settings=dict(o.settings, **{"masses.counterweight_radius_m": R})))
    return out


def _flux_option(p, sim, fe, price, n_elements):
    """The vector drive with the DP-optimal flux schedule (Eq. (3.59)), run in the kernel."""
    from rodpump.energy import optimize_flux

    try:
        o = optimize_flux(p, kernel=True, n_elements=n_elements)
    except (ParameterError, ValueError):
        return None
    run = o.kernel_runs.get("optimal") if o.kernel_runs else None
    if run is None:
        return None
    q = run.result.params
    opt = evaluate(q, name="vector control with the optimal flux trajectory", lever="flux",
                   drive="vector", front_end=fe, price_per_kwh=price, result=run.result,
                   settings={"supply.kind": "vector", "supply.flux_schedule": "optimal (DP)"})
    return opt


def _brute_force(p, sim, joint, factors, ok, objective, levers) -> dict:
    """Coarse grid over speed x counterweight radius with the joint optimum's drive and
    crank hole (the speeds scaled by the stroke ratio on another hole); only the levers
    the advice was given vary (the speed with "spm", the radius with "counterweight"), so
    the grid checks the same choice the joint optimum was made over."""
    from rodpump.energy.counterbalance import _with_radius

    drive0 = {"grid": "dol"}.get(p.supply.kind, p.supply.kind)
    d, fe = joint.drive, (joint.front_end if joint.drive != "dol" else "active")
    base = _with_drive(p, d) if d != drive0 else p
    geo = joint.params.geometry if joint.params is not None else p.geometry
    scale = p.geometry.stroke_m / geo.stroke_m
    base = replace(base, geometry=geo)
    R0 = p.masses.counterweight_radius_m
    ks = (factors[::2] if len(factors) > 4 else factors) if "spm" in levers else [1.0]
    ks = [k * scale for k in ks if 0.2 <= k * scale <= 1.5]
    rs = (0.8, 0.9, 1.0, 1.1, 1.2) if R0 > 0 and "counterweight" in levers else (1.0,)
    best = None
    n = 0
    for k in ks:
        try:
            q, st = _with_spm_factor(base, k, d)
        except ParameterError:
            continue
        for s in rs:
            qq = _with_radius(q, R0 * s) if s != 1.0 else q
            try:
                o = sim(qq, name=f"check: SPM x{k:.2f}, counterweight x{s:.2f}", lever="check",
                        drive=d, front_end=fe,
                        settings={**st, "masses.counterweight_radius_m": R0 * s})
            except ParameterError:
                continue
            n += 1
            if ok(o) and (best is None or _score(o, objective) < _score(best, objective)):
                best = o
    if best is None or joint.kwh_per_m3 is None:
        return {"best": joint, "gap_percent": 0.0, "n_runs": n}
    gap = 100.0 * (1.0 - best.kwh_per_m3 / joint.kwh_per_m3)
    return {"best": best, "gap_percent": float(gap), "n_runs": n}
