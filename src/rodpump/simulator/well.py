"""The whole installation as one validated parameter set (Fig. 1.9).

:class:`WellParams` groups the per-subsystem dataclasses and checks the
cross-subsystem constraints (rod length versus pump depth, rods inside the
tubing, ...).  :func:`build_model` turns it into the all-float
:class:`~rodpump.simulator.kernel.ModelNT` the compiled kernel runs.
"""

from __future__ import annotations

import math
import unicodedata
from dataclasses import dataclass, field

import numpy as np

from rodpump.errors import ParameterError, check_int, check_range
from rodpump.simulator.kernel import ModelNT, WellNT
from rodpump.simulator.motor import MotorParams, seed_motor_params
from rodpump.simulator.pump import PumpParams, tubing_friction_coefficient
from rodpump.simulator.pumping_unit import UnitGeometry, UnitMasses
from rodpump.simulator.reservoir import ReservoirParams
from rodpump.simulator.rod_string import (
    V_EPS_STUFFING_BOX,
    RodArrays,
    RodStringParams,
    RodTaper,
    discretize,
    static_displacements,
)
from rodpump.simulator.supply import GridSupply
from rodpump.simulator.transmission import TransmissionParams

G = 9.80665


@dataclass(frozen=True)
class FluidParams:
    """Produced liquid.

    Parameters
    ----------
    density_kgm3 : float  Liquid density (oil-water mixture) [kg/m^3].
    viscosity_Pas : float  Dynamic viscosity mu of Eq. (1.23) [Pa s].
    """

    density_kgm3: float = 950.0
    viscosity_Pas: float = 0.005

    def __post_init__(self):
        check_range("fluid.density_kgm3", self.density_kgm3, 500.0, 1500.0, unit="kg/m^3")
        check_range("fluid.viscosity_Pas", self.viscosity_Pas, 1e-4, 10.0, unit="Pa s")


@dataclass(frozen=True)
class WellboreParams:
    """Tubing and wellhead.

    Parameters
    ----------
    pump_depth_m : float  Depth of the pump (plunger at the bottom of the string) [m].
    tubing_outer_diameter_m, tubing_inner_diameter_m : float  [m].
    wellhead_pressure_Pa : float  Tubing-head (flow line) gauge pressure [Pa].
    tubing_friction_pressure_Pa : float  Extra discharge pressure from flow friction [Pa].
    """

    pump_depth_m: float = 1140.0
    tubing_outer_diameter_m: float = 0.073
    tubing_inner_diameter_m: float = 0.062
    wellhead_pressure_Pa: float = 1.0e6
    tubing_friction_pressure_Pa: float = 0.0

    def __post_init__(self):
        check_range("wellbore.pump_depth_m", self.pump_depth_m, 10.0, 6000.0, unit="m")
        check_range("wellbore.tubing_outer_diameter_m", self.tubing_outer_diameter_m, 0.03, 0.2,
                    unit="m")
        check_range("wellbore.tubing_inner_diameter_m", self.tubing_inner_diameter_m, 0.02,
                    self.tubing_outer_diameter_m, unit="m", hi_open=True)
        check_range("wellbore.wellhead_pressure_Pa", self.wellhead_pressure_Pa, 0.0, 5e7, unit="Pa")
        check_range("wellbore.tubing_friction_pressure_Pa", self.tubing_friction_pressure_Pa,
                    0.0, 2e7, unit="Pa")


@dataclass(frozen=True)
class SimulationSettings:
    """Numerical settings.

    Parameters
    ----------
    dt_s : float or None
        Fixed step [s]; ``None`` picks the largest step that keeps RK4 stable and
        accurate for the stiffest mode (rod elements, hydraulic spring, motor).
    output_dt_s : float  Spacing of recorded samples [s].
    max_cycles, min_cycles : int  Bounds on simulated pumping cycles.
    card_tolerance : float  Periodic steady state when the card changes less than this
        fraction of its load range between cycles (RMS) [-].
    balance_tolerance : float  ... and the annulus (in both level modes) and a partly
        drained tubing gain or lose less than this fraction of the volume produced per
        cycle [-].
    time_limit_s : float  Wall-clock limit of one run [s]: a run estimated to need more than
        this for one cycle is refused before it starts, a run that exceeds it stops with a
        SimulationError.
    level_mode : {"equilibrium", "transient"}
        ``equilibrium``: the annulus level is driven to the level at which inflow balances
        the pump intake (a secant step on the slow level variable after each cycle);
        ``transient``: the level evolves physically from its initial value.
    """

    dt_s: float | None = None
    output_dt_s: float = 0.005
    max_cycles: int = 40
    min_cycles: int = 3
    card_tolerance: float = 2e-3
    balance_tolerance: float = 0.01
    level_mode: str = "equilibrium"
    time_limit_s: float = 1800.0

    def __post_init__(self):
        if self.dt_s is not None:
            check_range("simulation.dt_s", self.dt_s, 1e-6, 0.01, unit="s")
        check_range("simulation.output_dt_s", self.output_dt_s, 1e-5, 1.0, unit="s")
        for nm in ("max_cycles", "min_cycles"):
            object.__setattr__(self, nm, check_int(f"simulation.{nm}", getattr(self, nm), 1, 10000))
        check_range("simulation.time_limit_s", self.time_limit_s, 1.0, 1e6, unit="s")
        if self.min_cycles > self.max_cycles:
            raise ParameterError(
                f"simulation.min_cycles = {self.min_cycles} must not exceed "
                f"simulation.max_cycles = {self.max_cycles}")
        check_range("simulation.card_tolerance", self.card_tolerance, 1e-7, 0.5)
        check_range("simulation.balance_tolerance", self.balance_tolerance, 1e-6, 1.0)
        if self.level_mode not in ("equilibrium", "transient"):
            raise ParameterError(
                f"simulation.level_mode = {self.level_mode!r} must be 'equilibrium' or 'transient'")


@dataclass(frozen=True)
class WellParams:
    """Complete parameter set of an installation (Fig. 1.9)."""

    name: str = "custom"
    description: str = ""
    motor: MotorParams = field(default_factory=seed_motor_params)
    supply: GridSupply = field(default_factory=GridSupply)
    transmission: TransmissionParams = field(default_factory=TransmissionParams)
    geometry: UnitGeometry = field(default_factory=lambda: UnitGeometry(
        1.1, 3.0, 2.29, 2.0, 2.0, 3.0, -1))
    masses: UnitMasses = field(default_factory=lambda: UnitMasses(4500.0, 1.4, 0.0, 2000.0, 600.0))
    rods: RodStringParams = field(default_factory=RodStringParams)
    pump: PumpParams = field(default_factory=PumpParams)
    fluid: FluidParams = field(default_factory=FluidParams)
    wellbore: WellboreParams = field(default_factory=WellboreParams)
    reservoir: ReservoirParams = field(default_factory=ReservoirParams)
    simulation: SimulationSettings = field(default_factory=SimulationSettings)

    def __post_init__(self):
        for sec, cls in _SECTION_TYPES.items():
            v = getattr(self, sec)
            if sec == "supply" and hasattr(v, "to_nt"):
                continue  # any supply object (grid, converter) that gives the kernel its data
            if not isinstance(v, cls):
                raise ParameterError(f"{sec} = {v!r} is not a {cls.__name__}")
        for nm in ("name", "description"):
            v = getattr(self, nm)
            if not isinstance(v, str):
                raise ParameterError(f"{nm} = {v!r} must be a string")
            # the name goes into file names, download headers, workbook sheets and
            # params.toml: one line of text; a description may have line breaks and tabs
            ok = "" if nm == "name" else "\n\r\t"
            bad = [c for c in v if (unicodedata.category(c) in ("Cc", "Cs") and c not in ok)]
            if bad:
                raise ParameterError(
                    f"{nm} = {v[:60]!r} contains the character {bad[0]!r}: a {nm} is "
                    f"{'one line of' if nm == 'name' else ''} printable text"
                    .replace("  ", " "))
        L = self.rods.length_m
        D = self.wellbore.pump_depth_m
        lo, hi = rod_length_range(D)
        if not lo <= L <= hi:
            rel = "shorter" if L < D else "longer"
            raise ParameterError(
                f"rods.tapers total length = {L:g} m is {rel} than wellbore.pump_depth_m = {D:g} m;"
                f" allowed range [{lo:g}, {hi:g}] m (the string must reach the pump: polished "
                f"rod, pony rods and the pump's own length make up at most "
                f"{ROD_SHORTFALL_FRACTION:.0%} or {ROD_SHORTFALL_MIN_M:g} m)")
        dmax = max(t.diameter_m for t in self.rods.tapers)
        idt = self.wellbore.tubing_inner_diameter_m
        if dmax * 1.5 > idt:
            raise ParameterError(
                f"rods.tapers diameter_m = {dmax:g} m does not fit the tubing: rod couplings "
                f"(about 1.5 x rod diameter) need wellbore.tubing_inner_diameter_m > "
                f"{1.5 * dmax:g} m, got {idt:g} m")
        if self.pump.plunger_diameter_m <= dmax:
            raise ParameterError(
                f"pump.plunger_diameter_m = {self.pump.plunger_diameter_m:g} m must exceed the "
                f"bottom rod diameter {dmax:g} m")
        if self.reservoir.casing_inner_diameter_m <= self.wellbore.tubing_outer_diameter_m:
            raise ParameterError(
                f"reservoir.casing_inner_diameter_m = {self.reservoir.casing_inner_diameter_m:g} m"
                f" must exceed wellbore.tubing_outer_diameter_m = "
                f"{self.wellbore.tubing_outer_diameter_m:g} m")

        check_operating_point(self)

    @property
    def rod_length_note(self) -> str:
        """How a rod string shorter than the pump depth is treated (empty when they match)."""
        d = self.wellbore.pump_depth_m - self.rods.length_m
        if abs(d) < 1e-6 * self.wellbore.pump_depth_m:
            return ""
        if d > 0:
            return (f"rod string {self.rods.length_m:g} m is {d:.3g} m ({d / self.wellbore.pump_depth_m:.1%})"
                    f" shorter than the pump depth {self.wellbore.pump_depth_m:g} m: the difference "
                    f"(polished rod, pony rods, pump) is taken as rigid and weightless; the fluid "
                    f"column uses the pump depth")
        return (f"rod string {self.rods.length_m:g} m is {-d:.3g} m longer than the pump depth "
                f"{self.wellbore.pump_depth_m:g} m: the extra length is modelled as rods; the fluid "
                f"column uses the pump depth")

    # -- derived quantities used by several layers
    @property
    def discharge_pressure_Pa(self) -> float:
        """Pump discharge pressure P_d: wellhead + liquid column + friction [Pa]."""
        wb = self.wellbore
        return (wb.wellhead_pressure_Pa + self.fluid.density_kgm3 * G * wb.pump_depth_m
                + wb.tubing_friction_pressure_Pa)

    def fluid_load_N(self, intake_pressure_Pa: float) -> float:
        """Static fluid load on the plunger A_pl (P_d - P_s), Eq. (1.22) [N]."""
        return self.pump.plunger_area_m2 * (self.discharge_pressure_Pa - intake_pressure_Pa)

    def replace(self, **changes) -> WellParams:
        import dataclasses

        return dataclasses.replace(self, **changes)


#: a rod string may be this much shorter than the pump depth (polished rod above the
#: stuffing box, pony rods, sinker bars and the pump's own length are often not listed)
ROD_SHORTFALL_FRACTION = 0.03
ROD_SHORTFALL_MIN_M = 30.0
#: ... and at most this much longer (stick-up of the polished rod, tolerance of tallies)
ROD_EXCESS_FRACTION = 0.01
#: nominal pumping speed (synchronous motor speed through the transmission) [1/min]
SPM_RANGE = (0.2, 40.0)
#: smallest polished-rod stroke of a pumping unit [m]
MIN_STROKE_M = 0.1
#: supply volts per hertz relative to the motor's rated V/f (flux): the motor model has no
#: saturation, so it is not valid far above rated flux; far below the motor cannot start
FLUX_RATIO_RANGE = (0.3, 1.6)
#: static rod stress (buoyant rod weight + fluid load) above which the string parts [Pa]
MAX_ROD_STRESS_PA = 1.0e9


def rod_length_range(pump_depth_m: float) -> tuple[float, float]:
    """Accepted total rod length for a pump depth [m] (see ``ROD_SHORTFALL_*``)."""
    D = float(pump_depth_m)
    short = max(ROD_SHORTFALL_FRACTION * D, min(ROD_SHORTFALL_MIN_M, 0.5 * D))
    return D - short, D * (1.0 + ROD_EXCESS_FRACTION)


def check_operating_point(p: WellParams) -> None:
    """Cross-parameter checks that the single ranges cannot express.

    Each refuses a combination the model cannot run or that is physically impossible, with
    a message naming the parameters: polished-rod stroke, nominal pumping speed, motor flux
    (supply V/f against the nameplate) and the static stress in the top rod of each taper.
    """
    g = p.geometry.to_nt()
    if not g.stroke >= MIN_STROKE_M:
        raise ParameterError(
            f"geometry.crank_radius_m = {p.geometry.crank_radius_m:g} m gives a polished-rod "
            f"stroke of {g.stroke:.3g} m; allowed stroke range [{MIN_STROKE_M:g}, inf) m "
            f"(check the unit geometry)")
    u_r = p.transmission.overall_ratio
    f = getattr(p.supply, "frequency_Hz", None)
    if f is not None:
        spm = f * 60.0 / p.motor.pole_pairs / u_r
        if not SPM_RANGE[0] <= spm <= SPM_RANGE[1]:
            raise ParameterError(
                f"nominal pumping speed = {spm:.3g} SPM (supply.frequency_Hz = {f:g} Hz, "
                f"motor.pole_pairs = {p.motor.pole_pairs}, transmission ratio u_r = z d2/d1 = "
                f"{u_r:.4g}) is outside the allowed range [{SPM_RANGE[0]:g}, {SPM_RANGE[1]:g}] SPM;"
                f" change transmission.gear_ratio or the sheave diameters")
        U = getattr(p.supply, "line_voltage_V", None)
        if U is not None:
            flux = (U / f) / (p.motor.rated_voltage_line_V / p.motor.rated_frequency_Hz)
            if not FLUX_RATIO_RANGE[0] <= flux <= FLUX_RATIO_RANGE[1]:
                lo = FLUX_RATIO_RANGE[0] * p.motor.rated_voltage_line_V * f / p.motor.rated_frequency_Hz
                hi = FLUX_RATIO_RANGE[1] * p.motor.rated_voltage_line_V * f / p.motor.rated_frequency_Hz
                raise ParameterError(
                    f"supply.line_voltage_V = {U:g} V at supply.frequency_Hz = {f:g} Hz is "
                    f"{flux:.3g} x the rated V/f of the motor (motor.rated_voltage_line_V = "
                    f"{p.motor.rated_voltage_line_V:g} V at {p.motor.rated_frequency_Hz:g} Hz); "
                    f"allowed range [{lo:.4g}, {hi:.4g}] V at this frequency")
    rho = p.fluid.density_kgm3
    F_fluid = p.fluid_load_N(0.0)
    below = F_fluid + p.rods.plunger_mass_kg * G
    loads = []
    for t in p.rods.tapers:
        loads.append((t.density_kgm3 - rho) * t.area_m2 * t.length_m * G)
    for i, t in enumerate(p.rods.tapers):
        F_top = below + sum(loads[i:])
        sigma = F_top / t.area_m2
        if sigma > MAX_ROD_STRESS_PA:
            raise ParameterError(
                f"rods.tapers[{i}].diameter_m = {t.diameter_m:g} m: the static load at the top of "
                f"this taper ({F_top / 1e3:.4g} kN: buoyant rods below + fluid load on "
                f"pump.plunger_diameter_m = {p.pump.plunger_diameter_m:g} m) is a stress of "
                f"{sigma / 1e6:.4g} MPa, above the {MAX_ROD_STRESS_PA / 1e6:g} MPa at which steel "
                f"rods part; use thicker rods or a smaller pump")


@dataclass(frozen=True)
class ModelInfo:
    """Derived numbers that the Python layer needs next to the compiled model."""

    rods: RodArrays
    u_static: np.ndarray      #: static rod displacements at the bottom of the stroke [m]
    phi0: float               #: rotation angle of the bottom of the stroke [rad]
    stroke_m: float
    u_r: float
    A_ann: float


def _supply_nt(p: WellParams, g, tr, ra, J_const):
    """Supply parameters for the kernel; a vector-controlled drive also needs the motor,
    the transmission ratio and the rotor-side inertia (speed-PI gains)."""
    if p.supply.kind != "vector":
        return p.supply.to_nt(float(g.phi_bottom))
    from rodpump.simulator.pumping_unit import unit_state

    J_u = unit_state(float(g.phi_bottom), g, p.masses.to_nt(), ra.m_top)[3]
    return p.supply.to_nt(float(g.phi_bottom), motor=p.motor, u_r=float(tr.u_r),
                          J_est=float(J_const + J_u / tr.u_r ** 2))


def build_model(p: WellParams, n_elements: int | None = None) -> tuple[ModelNT, ModelInfo]:
    """Compile-ready model of the installation.

    Returns
    -------
    (ModelNT, ModelInfo)
    """
    rho = p.fluid.density_kgm3
    ra = discretize(p.rods, rho, n_elements)
    g = p.geometry.to_nt()
    broken = p.rods.break_depth_m is not None
    pu = p.pump
    if not broken:
        # viscous drag of the plunger: Couette shear in the clearance, pi D L mu / delta
        if pu.plunger_clearance_m > 0.0:
            c_v = ra.c_v.copy()
            c_v[-1] += (math.pi * pu.plunger_diameter_m * pu.plunger_length_m
                        * p.fluid.viscosity_Pas / pu.plunger_clearance_m)
            ra = ra._replace(c_v=c_v)
    # Coulomb friction is smoothed over v_eps: keep its slope F_c/(v_eps m) inside the
    # explicit step (heavy plunger friction, a loose parted string on the tubing)
    v_eps = max(ra.v_eps, float(np.max(ra.F_c / ra.m)) * 2.5e-3 / 2.0)
    ra = ra._replace(v_eps=v_eps)
    # static string at the bottom of the stroke, fluid load on the standing valve
    u_st = static_displacements(ra, 0.0, 0.0)
    u_ref = float(u_st[-1])
    if not broken and pu.bottom_spacing_m < 0.0:
        # interference: the plunger rests on the bottom stop at x = -bottom_spacing
        compl = float(np.sum(1.0 / ra.K)) + 1.0 / pu.contact_stiffness_Nm
        u_st = static_displacements(ra, 0.0, pu.bottom_spacing_m / compl)
    tr = p.transmission.to_nt()
    mp = p.motor.to_nt()
    J_const = mp.J_rotor + tr.J_motor_side + tr.J_reduced
    wb = p.wellbore
    d_top = p.rods.tapers[0].diameter_m
    A_tub = math.pi / 4.0 * (wb.tubing_inner_diameter_m**2 - d_top**2)
    well = WellNT(P_wh=wb.wellhead_pressure_Pa, P_d=p.discharge_pressure_Pa,
                  u_n_ref=u_ref, broken=1.0 if broken else 0.0, J_const=J_const,
                  A_tub=A_tub, rho_tub=rho, L_tub=wb.pump_depth_m)
    # static top of the plunger: polished rod at the top, rods stretched by the full fluid load
    F_o_max = p.fluid_load_N(p.reservoir.casing_pressure_Pa)
    x_top_static = g.stroke - p.rods.static_stretch_m(F_o_max)
    A_wall = math.pi / 4.0 * (wb.tubing_outer_diameter_m**2 - wb.tubing_inner_diameter_m**2)
    # closed chamber quasi-static below 1/omega_h, omega_h the hydraulic spring on the
    # bottom node at the cage volume (the leak relaxation is then faster than the step bound)
    A_pl = pu.plunger_area_m2
    k_h = A_pl**2 * pu.liquid_bulk_modulus_Pa / pu.cage_volume_m3
    tau_q = 1.0 / math.sqrt((k_h + pu.contact_stiffness_Nm + ra.K[-1]) / ra.m[-1])
    R_tub = 0.0 if broken else tubing_friction_coefficient(
        p.rods.tapers, wb.tubing_inner_diameter_m, p.fluid.viscosity_Pas, pu.plunger_area_m2)
    pump = pu.to_nt(p.fluid.viscosity_Pas, rho, x_top_static, A_wall, tau_q, R_tub)
    res = p.reservoir.to_nt(rho, p.wellbore.tubing_outer_diameter_m, p.wellbore.pump_depth_m)
    M = ModelNT(motor=mp, grid=_supply_nt(p, g, tr, ra, J_const), trans=tr, geom=g, masses=p.masses.to_nt(),
                rods=ra, pump=pump, res=res, well=well)
    M = _all_float(M)
    info = ModelInfo(rods=ra, u_static=u_st, phi0=float(g.phi_bottom), stroke_m=float(g.stroke),
                     u_r=float(tr.u_r), A_ann=float(res.A_ann))
    return M, info


def _all_float(nt):
    """``nt`` (and the named tuples in it) with every integer in a ``float`` field as a
    float.  A parameter written as an integer (``pump_depth_m = 1155`` in a file or a
    ``--set``) reaches the tuples as a Python int; the compiled kernel would then be typed,
    and compiled, once more for that field (tens of seconds each time)."""
    ann = type(nt).__annotations__
    vals = []
    for name, v in zip(nt._fields, nt, strict=True):
        if isinstance(v, tuple) and hasattr(v, "_fields"):
            v = _all_float(v)
        elif getattr(ann.get(name), "__forward_arg__", ann.get(name)) in (float, "float") \
                and isinstance(v, (int, np.integer)) and not isinstance(v, bool):
            v = float(v)
        vals.append(v)
    return type(nt)(*vals)


def max_stable_dt(M: ModelNT, bottom_node: bool = True) -> tuple[float, str]:
    """Largest RK4 step that keeps the stiffest mode stable with margin [s].

    ``bottom_node=False`` leaves out the chamber's hydraulic spring and the barrel stops on
    the bottom node: the bound of the kernel's step when it sub-steps the stiff phases of
    the bottom node (``kernel.bottom_substeps``).

    RK4 is stable for purely imaginary eigenvalues up to |lambda| dt = 2.83; rodpump
    asks for |lambda| dt <= 2.5 on an upper (Gershgorin) bound of the eigenvalues of: rod elements, the
    liquid-filled chamber at its smallest volume acting as a spring on the bottom
    node, the barrel stops, and the motor's electrical eigenvalues.

    Returns
    -------
    (dt_max, reason)
    """
    ra = M.rods
    K = ra.K
    m = ra.m
    n = m.shape[0]
    w2 = 0.0
    why = "rod elements"
    lam_rod = 0.0
    for i in range(n):
        k_sum = K[i] + (K[i + 1] if i + 1 < n else 0.0)
        w2i = 2.0 * k_sum / m[i]
        # damping row (Gershgorin): structural dampers C = beta K and viscous c_v; for an
        # overdamped element the real eigenvalue c/m exceeds omega (RK4 limit -2.79 there)
        ci = (2.0 * (ra.Cs[i] + (ra.Cs[i + 1] if i + 1 < n else 0.0)) + ra.c_v[i]) / m[i]
        lam_i = 0.5 * (ci + math.sqrt(ci * ci - 4.0 * w2i)) if ci * ci > 4.0 * w2i \
            else math.sqrt(w2i)
        if w2i > w2:
            w2 = w2i
        if lam_i > lam_rod:
            lam_rod = lam_i
    if lam_rod**2 > w2 * (1.0 + 1e-12):
        w2 = lam_rod**2
        why = "rod elements (damping)"
    pp = M.pump
    if M.well.broken < 0.5 and bottom_node:
        V_min = pp.V_0 + pp.A_pl * pp.x_bottom  # cage volume
        k_h = pp.A_pl**2 * pp.K_L / max(V_min, 1e-9)
        wh2 = (k_h + pp.k_contact + K[-1]) / m[-1]
        if wh2 > w2:
            w2 = wh2
            why = "liquid-filled pump chamber (hydraulic spring) and barrel stops on the bottom node"
        # the relaxation of the closed chamber through its leaks is faster than 1/tau_q
        # only where the kernel takes the chamber as quasi-static (pump.closed_is_quasi_static)
    # laminar friction of the lifted column, a damper A_pl R_tub on the bottom node
    if M.well.broken < 0.5:
        lam_t = pp.A_pl * pp.R_tub / m[-1]
        if lam_t**2 > w2:
            w2 = lam_t**2
            why = "tubing friction of the lifted viscous column on the bottom node"
    # smoothed Coulomb friction F_c / (v_eps m) (a real eigenvalue)
    lam_c = float(np.max(ra.F_c / m)) / ra.v_eps
    if lam_c**2 > w2:
        w2 = lam_c**2
        why = "rod-tubing / plunger Coulomb friction"
    mp = M.motor
    w_s = 2 * math.pi * M.grid.f
    lam_motor = math.hypot(mp.d, w_s) + 1.0 / mp.T_r
    lam = math.sqrt(w2)
    if lam_motor > lam:
        lam = lam_motor
        why = "motor electrical dynamics"
    # stuffing-box Coulomb friction on the polished rod, smoothed over V_EPS_STUFFING_BOX: a
    # damper F_sb / v_eps on the rigid drive through the torque factor (TF <= 0.75 S)
    lam_sb = (ra.F_sb / V_EPS_STUFFING_BOX * (0.75 * M.geom.stroke / M.trans.u_r) ** 2
              / M.well.J_const)
    if lam_sb > lam:
        lam = lam_sb
        why = "stuffing-box friction (rods.stuffing_box_friction_N) on the rotor inertia"
    # viscous motor friction on the smallest rotor-referred inertia (a real eigenvalue)
    lam_fric = mp.B_friction / M.well.J_const
    if lam_fric > lam:
        lam = lam_fric
        why = "motor viscous friction (motor.B_friction_Nms) on the rotor inertia"
    return 2.5 / lam, why


_SECTION_TYPES = {
    "motor": MotorParams, "supply": GridSupply, "transmission": TransmissionParams,
    "geometry": UnitGeometry, "masses": UnitMasses, "rods": RodStringParams, "pump": PumpParams,
    "fluid": FluidParams, "wellbore": WellboreParams, "reservoir": ReservoirParams,
    "simulation": SimulationSettings,
}


def _replace(self, **changes):
    """A copy with the given fields changed (``dataclasses.replace``; validated again)."""
    import dataclasses

    return dataclasses.replace(self, **changes)


# every subsystem's parameter dataclass has ``.replace`` like WellParams, e.g.
# ``p.replace(pump=p.pump.replace(plunger_diameter_m=0.0445))``
for _cls in (*_SECTION_TYPES.values(), RodTaper):
    if "replace" not in _cls.__dict__:
        _cls.replace = _replace
