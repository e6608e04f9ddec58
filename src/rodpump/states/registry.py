"""Working states: named, documented changes of physical parameters with a severity scale.

Each :class:`State` turns a severity (a number with a physical meaning, given in
``severity_unit``) into changed physical parameters of a :class:`WellParams`; nothing
in the simulator knows about state names.  Severities are scaled to the well they are
applied to (a leak of severity 0.3 leaks 30 % of that pump's peak displacement rate at
the full valve differential), so one scale means the same on a 300 m and a 3000 m well.

States combine (``"gas_interference:0.4+travelling_valve_leak:0.3"``); the record of a
combination is the union of the states' ``labels`` (multi-label).  Section 2.3 of the
dissertation describes normal, gas, insufficient supply, travelling-valve leakage and
plunger hitting top/bottom; the others are the classic downhole card shapes of the
literature the seed cites (Gibbs; Brown; Takacs, *Sucker-Rod Pumping Handbook*, ch. 5).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

from rodpump.errors import ParameterError, allowed_range, not_in_range
from rodpump.simulator.pump import P_ATM
from rodpump.simulator.rod_string import couette_damping_factor
from rodpump.simulator.well import WellParams

G = 9.80665


@dataclass(frozen=True)
class State:
    """A working state of the well.

    Attributes
    ----------
    name : str  Identifier used in specs, e.g. ``"travelling_valve_leak"``.
    description : str  The physics in one line.
    severity_min, severity_max : float  Allowed severity range (in ``severity_unit``).
    severity_default : float  Severity when a spec gives none.
    severity_unit : str  What the severity number means.
    labels : tuple of str  Multi-label record of the state (``()`` for normal).
    physics : str  Longer documentation: which parameters change and how.
    drawn : tuple of float or None  ``(lo, hi)``: the severities the well population draws
        (``rodpump dataset generate``), inside the allowed range; ``None``: the allowed
        range.  It starts where the state shows on the card to the analyst who labels field
        cards, so a training sample's label is one an analyst would give it
        (:attr:`drawn_range`).
    """

    name: str
    description: str
    severity_min: float
    severity_max: float
    severity_default: float
    severity_unit: str
    labels: tuple
    physics: str
    apply: Callable = dataclasses.field(repr=False, compare=False, default=None)
    drawn: tuple = None

    @property
    def drawn_range(self) -> tuple:
        """``(lo, hi)`` severities the population draws (see ``drawn``)."""
        return tuple(self.drawn) if self.drawn is not None else (self.severity_min,
                                                                 self.severity_max)

    def to_dict(self) -> dict:
        return {"name": self.name, "description": self.description,
                "severity_min": self.severity_min, "severity_max": self.severity_max,
                "drawn_min": self.drawn_range[0], "drawn_max": self.drawn_range[1],
                "severity_default": self.severity_default, "severity_unit": self.severity_unit,
                "labels": list(self.labels), "physics": self.physics}


@dataclass(frozen=True)
class AppliedState:
    """One state of a spec with its severity."""

    state: State
    severity: float

    @property
    def name(self) -> str:
        return self.state.name

    def __str__(self) -> str:
        if self.state.severity_min == self.state.severity_max:
            return self.name
        return f"{self.name}:{self.severity:g}"


@dataclass(frozen=True)
class StateSpec:
    """A parsed combination of states, e.g. from ``"gas_interference:0.6+travelling_valve_leak"``.

    Attributes
    ----------
    items : tuple of AppliedState
    """

    items: tuple

    @property
    def names(self) -> tuple:
        return tuple(a.name for a in self.items)

    @property
    def labels(self) -> tuple:
        """Union of the states' labels, sorted (``()`` for normal)."""
        out = set()
        for a in self.items:
            out.update(a.state.labels)
        return tuple(sorted(out))

    @property
    def severities(self) -> dict:
        return {a.name: a.severity for a in self.items}

    @property
    def is_normal(self) -> bool:
        return not self.labels

    def __str__(self) -> str:
        return "+".join(str(a) for a in self.items) if self.items else "normal"


# ---- figures of a well that severities are scaled with ---------------------------------
@dataclass(frozen=True)
class WellFigures:
    """Nominal figures of a well used to scale severities (SI)."""

    spm: float           #: nominal strokes per minute [1/min]
    stroke_m: float      #: polished rod stroke [m]
    A_pl: float          #: plunger area [m^2]
    P_d: float           #: discharge pressure [Pa]
    P_in: float          #: nominal intake pressure (casing pressure) [Pa]
    q_peak: float        #: peak plunger displacement rate A_pl pi S_p N / 60 [m^3/s]
    q_mean: float        #: mean displacement rate A_pl S_p N / 60 [m^3/s]
    fluid_load_N: float  #: A_pl (P_d - P_in) [N]
    rod_weight_N: float  #: buoyant rod weight [N]


def well_figures(p: WellParams) -> WellFigures:
    """Nominal figures of ``p`` (no simulation: kinematics and statics only).

    The plunger stroke is the polished rod stroke less the static stretch of the rods under
    the fluid load (at casing pressure), at least 30 % of the stroke.
    """
    f = p.supply.frequency_Hz
    n_mot = 60.0 * f / p.motor.pole_pairs * 0.98
    spm = n_mot / p.transmission.overall_ratio
    S = p.geometry.stroke_m
    A = p.pump.plunger_area_m2
    P_d = p.discharge_pressure_Pa
    P_in = p.reservoir.casing_pressure_Pa
    F_o = A * (P_d - P_in)
    S_p = max(S - p.rods.static_stretch_m(F_o), 0.3 * S)
    return WellFigures(spm=spm, stroke_m=S, A_pl=A, P_d=P_d, P_in=P_in,
                       q_peak=A * math.pi * S_p * spm / 60.0, q_mean=A * S_p * spm / 60.0,
                       fluid_load_N=F_o,
                       rod_weight_N=p.rods.buoyant_weight_N(p.fluid.density_kgm3))


def _rep(p: WellParams, section: str, **kw) -> WellParams:
    return p.replace(**{section: dataclasses.replace(getattr(p, section), **kw)})


def orifice_area_for(Q: float, dP: float, rho: float) -> float:
    """Effective orifice area ``C_d A`` passing ``Q`` at ``dP``: ``Q / sqrt(2 dP / rho)`` [m^2]."""
    return Q / math.sqrt(2.0 * max(dP, 1.0) / rho)


# ---- the states -------------------------------------------------------------------------
def _normal(p, s, f):
    return p


#: largest free gas-liquid ratio drawn into a gassy pump [m^3/m^3, gas at P_ATM and
#: standard temperature per m^3 of liquid]: the free gas left in the liquid past the
#: intake's natural separation (20 m^3/m^3, about 110 scf/bbl: part of a producing GLR of
#: some 20-200 m^3/m^3, the rest venting up the annulus; 10 m^3/m^3 was tried, see
#: docs/validation.md)
GAS_FREE_GLR_MAX = 20.0


def free_gas_intake_pressure(alpha: float, glr: float = GAS_FREE_GLR_MAX) -> float:
    """Absolute intake pressure [Pa] at which a free gas-liquid ratio ``glr`` [m^3/m^3 at
    P_ATM] occupies the volume fraction ``alpha`` [-] of the drawn mixture.

    Gas law (ideal gas, intake temperature taken at the standard one, z = 1): the gas of
    one m^3 of liquid fills ``v = glr P_ATM / p`` [m^3] at the absolute pressure ``p``, so
    ``alpha = v / (1 + v)`` and ``p = glr P_ATM (1 - alpha) / alpha``.
    """
    return glr * P_ATM * (1.0 - alpha) / alpha


def _equilibrium_submergence(p, q_liq: float) -> float | None:
    """Submergence [m] where the reservoir delivers ``q_liq`` [m^3/s] (IPR inverted;
    the level given with the well if it is given), ``None`` if the well cannot."""
    r = p.reservoir
    rho = p.fluid.density_kgm3
    h = r.given_submergence_m(rho, p.wellbore.pump_depth_m)
    if h is not None:
        return h
    if r.ipr == "vogel":
        y = q_liq / max(r.vogel_qmax_m3s, 1e-30)
        if y >= 1.0:
            return None
        x = (-0.2 + math.sqrt(0.04 + 3.2 * (1.0 - y))) / 1.6  # 0.8x^2 + 0.2x = 1 - y
        P_wf = x * r.reservoir_pressure_Pa
    else:
        if r.productivity_index_m3sPa <= 0.0:
            return None
        P_wf = r.reservoir_pressure_Pa - q_liq / r.productivity_index_m3sPa
    return (P_wf - r.casing_pressure_Pa) / (rho * G) - r.perforation_offset_m


def _gas_interference(p, s, f):
    # free gas enters with the liquid at the well's own intake pressure: the casing pressure
    # [Pa] drawn with the well (a well condition, not the fault's) plus the submergence; the
    # chamber compresses it polytropically from there to P_d (pump.compression_travel).
    # A free gas-liquid ratio R [m^3/m^3 at P_ATM] fills alpha = v/(1+v), v = R P_ATM/p, of
    # the drawn volume at the absolute intake pressure p, so a free-gas fraction s needs
    # p <= GAS_FREE_GLR_MAX P_ATM (1-s)/s (free_gas_intake_pressure): gas interference is a
    # low-submergence condition (the level near an intake set above the perforations, where
    # the pump draws the gas the annulus would vent). A well whose inflow balance holds the
    # level higher has its level held at that pressure (not below the gas-entry height, so
    # no annulus gas comes in), which sets the compression ratio (P_d + P_atm)/p and the
    # travel before the travelling valve opens.
    r = p.reservoir
    rho = p.fluid.density_kgm3
    p = _rep(p, "pump", free_gas_fraction=s)
    h_own = _equilibrium_submergence(p, (1.0 - s) * f.q_mean)
    h_max = (free_gas_intake_pressure(s) - P_ATM - r.casing_pressure_Pa) / (rho * G)
    h_max = min(max(h_max, r.gas_entry_height_m), p.wellbore.pump_depth_m)
    if h_own is not None and h_own <= h_max:
        return p
    return _rep(p, "reservoir", submergence_m=h_max, dynamic_fluid_level_m=None,
                pump_intake_pressure_Pa=None, initial_submergence_m=None)


def _gas_lock(p, s, f):
    # a gas-filled pump with a dead volume so large that compressing the gas from the intake
    # pressure over the compression ratio (V_dead + A S_p) / V_dead cannot reach the
    # discharge pressure: submerged pump at P_in = P_d / 6, dead volume one plunger
    # displacement (ratio 2, 2^1.2 = 2.3 < 6); only the liquid fraction gets through
    P_in = f.P_d / 6.0
    r = p.reservoir
    p = _rep(p, "reservoir", casing_pressure_Pa=min(r.casing_pressure_Pa, 0.5 * P_in),
             pump_intake_pressure_Pa=P_in, dynamic_fluid_level_m=None, submergence_m=None,
             initial_submergence_m=None)
    S_p = f.q_mean * 60.0 / (f.spm * f.A_pl)
    return _rep(p, "pump", free_gas_fraction=s,
                cage_volume_m3=min(0.1, max(p.pump.cage_volume_m3, f.A_pl * S_p)))


def _fluid_pound(p, s, f):
    # the reservoir delivers only (1 - s) of the pump displacement even at zero submergence
    r = p.reservoir
    rho = p.fluid.density_kgm3
    q = (1.0 - s) * f.q_mean
    # a pumped-off well: the level at the intake, the barrel part-filled with annulus gas at
    # the well's own casing pressure P_c [Pa] (drawn with the well, not set by the fault);
    # the gas collapses over the compression ratio (P_d + P_atm) / (P_c + P_atm), and the
    # load falls over the travel that ratio gives (pump.compression_travel): sharp at a low
    # casing pressure, rounder at a high one
    P_wf0 = r.casing_pressure_Pa + rho * G * r.perforation_offset_m
    P_res = max(r.reservoir_pressure_Pa, P_wf0 + 2e5)
    if r.ipr == "vogel":
        x = P_wf0 / P_res
        return _rep(p, "reservoir", reservoir_pressure_Pa=P_res,
                    vogel_qmax_m3s=q / (1 - 0.2 * x - 0.8 * x * x))
    return _rep(p, "reservoir", reservoir_pressure_Pa=P_res,
                productivity_index_m3sPa=min(1e-8, q / (P_res - P_wf0)))


def _leak_area(p, s, f, seat_d):
    """Damaged-seat orifice C_d A leaking s x the peak displacement at P_d - P_in."""
    CA = orifice_area_for(s * f.q_peak, f.P_d - f.P_in, p.fluid.density_kgm3)
    return min(CA, math.pi * seat_d**2 / 4.0)


def _tv_leak(p, s, f):
    return _rep(p, "pump", tv_leak_area_m2=_leak_area(p, s, f, p.pump.tv_seat_diameter_m))


def _sv_leak(p, s, f):
    return _rep(p, "pump", sv_leak_area_m2=_leak_area(p, s, f, p.pump.sv_seat_diameter_m))


def _double_leak(p, s, f):
    return _rep(p, "pump", tv_leak_area_m2=_leak_area(p, s, f, p.pump.tv_seat_diameter_m),
                sv_leak_area_m2=_leak_area(p, s, f, p.pump.sv_seat_diameter_m))


def _hitting_top(p, s, f):
    return _rep(p, "pump", top_spacing_m=-s)


def _hitting_bottom(p, s, f):
    return _rep(p, "pump", bottom_spacing_m=-s)


def _unanchored(p, s, f):
    return _rep(p, "pump", unanchored_tubing_length_m=s * p.wellbore.pump_depth_m)


#: shallowest break drawn, as a share of the string length: fatigue, the cause of most rod
#: breaks, is worst where the minimum stress is lowest (Goodman), i.e. low in the string
ROD_PARTING_MIN_DEPTH = 0.3
#: shallowest break the population draws [-]: the real parted cards of the development set
#: (docs/validation.md) have the minimum load of the field's normal cards (median 21.7 kN
#: against 21.4 kN), i.e. the string hangs nearly whole, as for breaks in the bottom taper
#: (fatigue, buckling, wear) and pump-end disconnects (pull rod, plunger)
ROD_PARTING_DRAWN_MIN = 0.7


def _rod_parting(p, s, f):
    L = p.rods.length_m
    # rod-tubing friction is a force per length of rod in contact (side load x friction
    # coefficient): the string left hanging keeps the intact string's share of it,
    # s x rods.coulomb_friction_N (the simulator spreads the given total over the
    # remaining length); the loose lower end knocks against the tubing, which damps the
    # string's own vibration (stiffness-proportional damping)
    return _rep(p, "rods", break_depth_m=s * L,
                coulomb_friction_N=s * p.rods.coulomb_friction_N,
                structural_damping_s=max(p.rods.structural_damping_s, 2e-3))


def _tubing_leak(p, s, f):
    D = p.wellbore.pump_depth_m
    z = 0.6 * D
    rho = p.fluid.density_kgm3
    dP = p.wellbore.wellhead_pressure_Pa + rho * G * z - p.reservoir.casing_pressure_Pa
    return _rep(p, "reservoir", tubing_leak_area_m2=min(1e-3, orifice_area_for(
        s * f.q_mean, dP, rho)), tubing_leak_depth_m=z)


def _heavy_oil(p, s, f):
    # viscous drag on the rods: Couette flow in the rod-tubing annulus,
    # F/L = 2 pi mu v / ln(D_t / d_r), as Gibbs' damping factor D = 2 L c / (pi a); the
    # drag of the well's own viscosity is replaced by that of the heavy oil
    rods, Dt = p.rods, p.wellbore.tubing_inner_diameter_m
    D_add = (couette_damping_factor(rods, Dt, s)
             - couette_damping_factor(rods, Dt, p.fluid.viscosity_Pas))
    p = _rep(p, "fluid", viscosity_Pas=s)
    return _rep(p, "rods", damping_factor=min(5.0, rods.damping_factor + max(D_add, 0.0)))


def _flowing(p, s, f):
    # reservoir pressure lifts the liquid to s x P_d at the intake, held there (the inflow
    # follows): below 1 the valves open in quick succession, above 1 both stand open while
    # the plunger is slow (kernel mode FLOWING) and the well flows through the pump.  A
    # full annulus cannot exceed P_c + rho g D: above that the casing carries gas pressure.
    r = p.reservoir
    rho = p.fluid.density_kgm3
    D = p.wellbore.pump_depth_m
    P_target = s * f.P_d
    P_c = max(r.casing_pressure_Pa, P_target - rho * G * (D - 10.0))
    return _rep(p, "reservoir", casing_pressure_Pa=P_c, pump_intake_pressure_Pa=P_target,
                dynamic_fluid_level_m=None, submergence_m=None)


def _sticking(p, s, f):
    return _rep(p, "rods", plunger_friction_N=min(1e5, s * f.fluid_load_N))


def _worn(p, s, f):
    pu = p.pump
    mu = p.fluid.viscosity_Pas
    dP = max(f.P_d - f.P_in, 1e5)
    delta = (s * f.q_peak * 12.0 * mu * pu.plunger_length_m
             / (math.pi * pu.plunger_diameter_m * dP)) ** (1.0 / 3.0)
    return _rep(p, "pump", plunger_clearance_m=min(1e-3, delta))


def _over_cb(p, s, f):
    return _rep(p, "masses", counterweight_mass_kg=p.masses.counterweight_mass_kg * (1 + s))


def _under_cb(p, s, f):
    return _rep(p, "masses", counterweight_mass_kg=p.masses.counterweight_mass_kg * (1 - s))


#: Liquid viscosities the population draws for ``heavy_oil`` [Pa s].  The rods must fall
#: under their buoyant weight against the viscous drag (rods' Couette drag, the column they
#: displace up the annulus, :func:`rodpump.simulator.pump.tubing_downstroke_friction_N_s_m`,
#: and the plunger's shear): at the peak polished-rod speed that drag is 0.34 of the
#: buoyant weight at 0.3 Pa s (median of 80 population wells), 0.57 at 0.5 and 1.15 at
#: 1.0 Pa s, where 59 % of the wells could not run at their speed (rod float, the
#: "rod hang-up" that moved the most viscous primary heavy oil to progressing-cavity pumps:
#: Dunn, Matthews and Zahacy, SPE 30271, 1995).  Up to 1.0 Pa s stays allowed in a spec.
HEAVY_OIL_DRAWN = (0.05, 0.5)

#: Severities the population draws (``State.drawn``): from where each state shows on the
#: card, so that a training sample carries the label an analyst reading the card would
#: give it (below, the card lies within the spread of normal cards, whose unloading takes
#: 8-17 % of the stroke on the real cards of docs/validation.md).  A valve leaking s x the
#: peak displacement rate lets the load go where the plunger is slower than the leak: at
#: s = 0.15 in the last 4 % of seed-default's plunger stroke (0.5: the last 11 %; the
#: nominal sinusoid's sin(theta) < s gives 0.6 % and 7 %).  Free gas of s of the intake
#: volume opens the travelling valve s (1 - (P_in/P_d)^(1/n)) < s into the downstroke, a
#: fillage 1 - s knocks s into it: under 15 %, inside a full pump's unloading.  A plunger
#: tagging a stop by less than 3 cm (bottom) or 5 cm (top) is within 2 % of a 2.5 m stroke.
#: Rod partings are drawn in the lower 30 % of the string (:data:`ROD_PARTING_DRAWN_MIN`).
_STATES = (
    State("normal", "pump full, valves tight, string intact: near-rectangular card", 0.0, 0.0,
          0.0, "-", (), "No parameter changes.", _normal),
    State("gas_interference",
          "free gas enters with the liquid; it must be compressed on the downstroke, so the "
          "travelling valve opens late and the load falls gradually",
          0.05, 0.8, 0.4, "free-gas volume fraction at intake conditions", ("gas_interference",),
          "pump.free_gas_fraction = severity (polytropic gas in the chamber, "
          "Eqs. (1.23)-(1.24)) at the well's own intake pressure (its casing pressure and "
          "submergence), the level held no higher than where a free gas-liquid ratio of "
          "GAS_FREE_GLR_MAX (20 m^3/m^3) fills that fraction (gas law, "
          "free_gas_intake_pressure): the load falls over the travel that compresses the "
          "gas to P_d.",
          _gas_interference,
          drawn=(0.15, 0.8)),
    State("gas_lock",
          "so much gas and dead volume that the compression never reaches the discharge "
          "pressure: the travelling valve stays shut and the pump delivers nothing",
          0.85, 0.95, 0.9, "free-gas volume fraction at intake conditions", ("gas_lock",),
          "pump.free_gas_fraction = severity, pump.cage_volume_m3 = one plunger displacement "
          "(compression ratio 2) and the intake pressure held at P_d/6.", _gas_lock),
    State("fluid_pound",
          "inflow smaller than the pump displacement: the barrel fills partly, the load stays "
          "high into the downstroke and drops sharply when the plunger hits the liquid",
          0.1, 0.7, 0.4, "1 - inflow at zero submergence / mean pump displacement",
          ("fluid_pound",),
          "Reservoir PI (or Vogel q_max) set so that the inflow at zero submergence is "
          "(1 - severity) of the mean displacement; the level falls to the intake and the "
          "pump draws annulus gas at the well's own casing pressure.",
          _fluid_pound, drawn=(0.15, 0.7)),
    State("travelling_valve_leak",
          "worn or cut travelling valve leaks liquid back into the chamber on the upstroke: "
          "late load pick-up, upstroke load falling away, thin card",
          0.05, 1.0, 0.4, "leak at the full differential / peak plunger displacement rate",
          ("travelling_valve_leak",),
          "pump.tv_leak_area_m2: a damaged-seat orifice (Q = C_d A sqrt(2 dP/rho)) that leaks "
          "severity x the peak displacement rate at P_d - P_c.", _tv_leak,
          drawn=(0.15, 1.0)),
    State("standing_valve_leak",
          "leaking standing valve lets the chamber bleed to the intake on the downstroke: "
          "late unloading, early load pick-up, lower line rises",
          0.05, 1.0, 0.4, "leak at the full differential / peak plunger displacement rate",
          ("standing_valve_leak",),
          "pump.sv_leak_area_m2: a damaged-seat orifice that leaks severity x the peak "
          "displacement rate at P_d - P_c.", _sv_leak, drawn=(0.15, 1.0)),
    State("double_valve_leak", "both valves leak: a thin, rounded card with little production",
          0.05, 1.0, 0.3, "leak of each valve / peak plunger displacement rate",
          ("travelling_valve_leak", "standing_valve_leak"),
          "Both valve leaks as in the single-valve states.", _double_leak,
          drawn=(0.15, 1.0)),
    State("hitting_top",
          "plunger spaced too high: it strikes the top of the barrel at the top of the "
          "upstroke, a load spike and shock on the surface card",
          0.0, 0.3, 0.1, "interference at the top [m]", ("hitting_top",),
          "pump.top_spacing_m = -severity: the top stop severity metres below the plunger's "
          "static top position; impact stiffness pump.contact_stiffness_Nm and damping "
          "pump.contact_damping_Nsm.", _hitting_top, drawn=(0.05, 0.3)),
    State("hitting_bottom",
          "plunger spaced too low: it strikes the standing valve cage at the bottom of the "
          "downstroke, a load dip and shock that travels up the rods",
          0.0, 0.1, 0.05, "interference at the bottom [m]", ("hitting_bottom",),
          "pump.bottom_spacing_m = -severity: the cage severity metres above the plunger's "
          "static bottom position (at most 0.1 m: a plunger set down on the cage over more "
          "polished-rod travel than that puts the lower rods in a compression of several kN, "
          "far above the buckling load of a rod between couplings (pi^2 E I / l^2, about "
          "0.2 kN for 3/4 in rods 25 ft long), and the string fails within days; the hitting "
          "wells surveyed tag the cage with the plunger still moving).", _hitting_bottom,
          drawn=(0.03, 0.1)),
    State("rod_parting",
          "the string parted: the card is a thin, flat band at the weight of the rods above "
          "the break, stepped by rod-tubing friction",
          ROD_PARTING_MIN_DEPTH, 0.95, 0.85, "break depth / string length", ("rod_parting",),
          "rods.break_depth_m = severity x length; the string left hanging keeps the intact "
          "string's rod-tubing friction per metre (severity x rods.coulomb_friction_N), "
          "structural damping at least 2 ms (the loose end knocks on the tubing).  The "
          "population draws breaks in the lower 30 % of the string (severity 0.7-0.95; the "
          "real parted cards hang nearly the whole string): most rod breaks are fatigue "
          "failures, and "
          "the Goodman allowable stress range (API RP 11BR) grows with the minimum stress, "
          "which is highest at the top (the weight of the rods below); in an equal-top-stress "
          "taper design the lower tapers have the smallest allowable range at the same peak "
          "stress, and the lowest rods also buckle and wear on the tubing on the downstroke.",
          _rod_parting, drawn=(ROD_PARTING_DRAWN_MIN, 0.95)),
    State("tubing_leak",
          "a hole in the tubing returns part of the lift to the annulus: normal-looking card "
          "with less production and a lower fluid load",
          0.05, 0.8, 0.3, "leak at the tubing-annulus differential / mean pump rate",
          ("tubing_leak",),
          "reservoir.tubing_leak_area_m2 (orifice) sized for severity x the mean displacement "
          "at the hole, 60 % of the pump depth.", _tubing_leak),
    State("heavy_oil",
          "viscous oil drags on rods and plunger: upstroke load raised, downstroke load "
          "lowered, rounded corners, slower rod fall",
          0.05, 1.0, 0.3, "liquid viscosity [Pa s]", ("heavy_oil",),
          "fluid.viscosity_Pas = severity; Gibbs damping factor raised by the Couette drag "
          "2 pi mu / ln(D_t/d_r) of each taper; the liquid column the rising plunger lifts "
          "needs the laminar annulus force beyond the rods' Couette drag, A_pl R v_pl "
          "(pump.tubing_friction_coefficient, applied to every well by its viscosity). "
          "The population draws 0.05-0.5 Pa s: above that the downstroke drag exceeds "
          "half the buoyant rod weight on most population wells (rod fall).",
          _heavy_oil, drawn=HEAVY_OIL_DRAWN),
    State("flowing_well",
          "reservoir pressure lifts the liquid to the pump discharge pressure: the valves open "
          "almost together (above 1 both stand open) and the card collapses to a thin band "
          "near the rod weight",
          0.8, 1.1, 0.9, "pump intake pressure / discharge pressure", ("flowing_well",),
          "reservoir.pump_intake_pressure_Pa = severity x P_d, held (casing gas pressure "
          "added where a full annulus cannot reach it); above 1 the pump runs with both "
          "valves open while the plunger is slower than the flow.", _flowing),
    State("sticking_plunger",
          "sand or a tight barrel: plunger-barrel friction adds to the upstroke and subtracts "
          "from the downstroke load, with sharp steps at the reversals",
          0.05, 0.5, 0.2, "plunger friction / fluid load", ("sticking_plunger",),
          "rods.plunger_friction_N = severity x fluid load (Coulomb).", _sticking),
    State("worn_pump",
          "worn plunger and barrel: laminar slippage past the plunger (~ clearance^3) like "
          "a travelling-valve leak, growing with the differential",
          0.05, 0.6, 0.25, "slippage at the full differential / peak displacement rate",
          ("worn_pump",),
          "pump.plunger_clearance_m from the slippage formula pi D delta^3 dP / (12 mu L) = "
          "severity x peak displacement rate.", _worn),
    State("unanchored_tubing",
          "tubing free to stretch: the barrel follows the fluid load transfer, so load pick-up "
          "and release take extra plunger travel (slanted sides, shorter effective stroke)",
          0.2, 1.0, 1.0, "unanchored tubing length / pump depth", ("unanchored_tubing",),
          "pump.unanchored_tubing_length_m = severity x depth; the barrel moves by "
          "A_pl L_t (P_d - P) / (E A_t).", _unanchored),
    State("over_counterbalanced",
          "too much counterweight: the downstroke carries the peak gearbox torque and motor "
          "power (seen on the power curve)",
          0.1, 0.5, 0.25, "counterweight excess fraction", ("over_counterbalanced",),
          "masses.counterweight_mass_kg x (1 + severity).", _over_cb),
    State("under_counterbalanced",
          "too little counterweight: the upstroke carries the peak torque and motor power",
          0.1, 0.5, 0.25, "counterweight deficit fraction", ("under_counterbalanced",),
          "masses.counterweight_mass_kg x (1 - severity).", _under_cb),
)
_BY_NAME = {s.name: s for s in _STATES}


def list_states() -> list[State]:
    """Every working state, in documentation order."""
    return list(_STATES)


def get_state(name: str) -> State:
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ParameterError(f"state = {name!r} is not a known working state "
                             f"(known: {', '.join(_BY_NAME)})") from None


def parse_state_spec(spec) -> StateSpec:
    """Parse ``"NAME[:SEVERITY]+NAME[:SEVERITY]..."`` into a :class:`StateSpec`.

    Also accepts a :class:`StateSpec` (returned as is), ``None``/``""`` (normal) or a list
    of strings / ``(name, severity)`` pairs.  Severities default to each state's
    ``severity_default``; a severity outside the state's range, an unknown name or a
    repeated state raises :class:`ParameterError`.
    """
    if isinstance(spec, StateSpec):
        return spec
    if spec is None:
        return StateSpec(())
    if isinstance(spec, str):
        parts = [s.strip() for s in spec.split("+")] if spec.strip() else []
    else:
        parts = list(spec)
    items = []
    seen = set()
    for part in parts:
        if isinstance(part, str):
            if not part:
                raise ParameterError(f"state spec {spec!r} has an empty term (look at the '+')")
            name, _, sev = part.partition(":")
            name = name.strip()
            sev = sev.strip()
        else:
            name, sev = part
        st = get_state(name)
        if sev in ("", None):
            v = st.severity_default
        else:
            try:
                v = float(sev)
            except (TypeError, ValueError):
                raise not_in_range(f"state {name} severity", sev, "a number",
                                   f"{allowed_range(st.severity_min, st.severity_max)} "
                                   f"({st.severity_unit})") from None
            if not math.isfinite(v) or not st.severity_min <= v <= st.severity_max:
                raise ParameterError(
                    f"state {name} severity = {v:g} is outside the allowed range "
                    f"[{st.severity_min:g}, {st.severity_max:g}] ({st.severity_unit})")
        if name in seen:
            raise ParameterError(f"state spec {spec!r} names {name} twice")
        seen.add(name)
        if name == "normal":
            continue
        items.append(AppliedState(st, v))
    return StateSpec(tuple(items))


def apply_states(params: WellParams, spec) -> WellParams:
    """The well ``params`` in the working state(s) ``spec`` (string or :class:`StateSpec`).

    States are applied in the order given, each scaled with the figures of the original
    well.  The description of the result records the spec.
    """
    sp = parse_state_spec(spec)
    if not sp.items:
        return params
    f = well_figures(params)
    p = params
    for a in sp.items:
        p = a.state.apply(p, a.severity, f)
    desc = (params.description + " " if params.description else "") + f"[state {sp}]"
    return p.replace(description=desc)
