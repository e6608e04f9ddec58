"""Downhole pump: plunger load, chamber pressure, valves, leakage, Eqs. (1.22)-(1.24).

State of the pump chamber
-------------------------
* ``P``  chamber (pump) pressure [Pa];
* ``G``  gas content ``G = V_g p^(1/n)`` [m^3 Pa^(1/n)], so that the free-gas volume at
  pressure P is ``V_g = G p^(-1/n)`` (polytropic gas, exponent n, as in Eqs. (1.23)-(1.24)),
  with ``p = P + P_atm`` the *absolute* pressure (all other pressures in rodpump are gauge);
* the valve mode (Table 3): ``CLOSED`` (expansion on the upstroke, compression on the
  downstroke), ``SUCTION`` (standing valve open, pumping phase), ``DISCHARGE``
  (travelling valve open, discharging phase), and ``FLOWING`` (both valves open: the
  intake pressure exceeds the discharge pressure and the well flows through the pump,
  :func:`flowing_flows`).

With both valves closed the chamber obeys the mass balance of Eqs. (1.23)/(1.24)
generalised to a compressible liquid,

    dP/dt = (Q_leak_in - A_pl v_pl) / (V_L/K_L + V_g/(n P)),

where ``V_L = V_ch - V_g`` is the liquid volume and ``K_L`` its (effective) bulk modulus.
Without gas this is the stiff "hydraulic spring" the reading guide warns about; the
liquid term keeps it finite and the integrator resolves it (see ``kernel``).
With a valve open the chamber pressure is algebraic (Table 3): ``P = P_s - dP_s`` or
``P = P_d + dP_d`` with orifice losses ``dP = rho/2 (Q / (C_d A_v))^2``.

Leakage (all flows into the chamber)
------------------------------------
* plunger-barrel slippage, the slippage formula of an eccentric annulus: Poiseuille
  ``pi D delta^3 (1 + 1.5 e^2) / (12 mu L_p) (P_d - P)`` (Eq. (1.23)'s term with the
  eccentricity factor) minus the Couette drag of the moving plunger ``pi D delta v_pl / 2``;
* a damaged seat of either valve is an orifice, ``Q = C_d A sqrt(2 |dP| / rho) sign(dP)``,
  turning laminar (linear) below ``DP_LAMINAR`` so that the law is smooth through zero;
* optional linear leak conductances ``Q = k dP`` (kept for compatibility).

With strong leakage and little gas the closed chamber relaxes to its leak balance much faster
than anything else moves (time constant ``C/G``: capacitance over leak conductance).  Below
``tau_q`` (the inverse hydraulic-spring frequency, set by ``well.build_model``) the closed
chamber pressure is therefore taken as algebraic, the root of ``Q_leak(P) = A_pl v_pl``
(:func:`closed_balance_pressure`); above it the ODE is integrated.  This keeps the explicit
step of the rod string for any leak size.

Unanchored tubing
-----------------
When the tubing is not anchored at the pump, the barrel moves with the tubing stretch: the
tubing carries ``A_pl (P - P_in)`` more when the chamber pressure is P, so the barrel rises
by ``c_tub (P_d - P)`` relative to its position with the fluid load on the standing valve,
``c_tub = A_pl L_t / (E A_t)``.  The plunger position relative to the barrel is
``x_pl - c_tub (P_d - P)`` and the closed-chamber capacitance gains ``A_pl c_tub``.

Sign conventions: plunger velocity ``v_pl`` positive upwards; flows positive into the chamber.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numba

from rodpump.errors import ParameterError, check_range

P_ATM = 101325.0  #: [Pa]
P_ABS_FLOOR = 1e3  #: absolute pressure floor of the gas law, guards against overshoot [Pa]
DP_LAMINAR = 2e4  #: pressure difference below which a leak orifice turns laminar [Pa]
E_STEEL = 2.07e11  #: Young's modulus of tubing steel [Pa]

CLOSED = 0
SUCTION = 1
DISCHARGE = 2
FLOWING = 3
MODE_NAMES = ("closed", "suction", "discharge", "flowing")


class PumpNT(NamedTuple):
    A_pl: float      #: plunger area [m^2]
    D_pl: float      #: plunger diameter [m]
    V_0: float       #: chamber volume at plunger position x_pl = 0 [m^3]
    x_bottom: float  #: plunger position of the bottom stop (standing valve cage) [m]
    x_top: float     #: plunger position of the top stop [m]
    k_contact: float  #: contact stiffness at the stops [N/m]
    c_contact: float  #: contact damping at the stops [N s/m]
    k_pb: float      #: slippage conductance pi D delta^3 (1 + 1.5 e^2)/(12 mu L_p) [m^3/(s Pa)]
    a_couette: float  #: Couette drag area pi D delta / 2 [m^2]
    k_tv_leak: float  #: travelling-valve linear leak conductance [m^3/(s Pa)]
    k_sv_leak: float  #: standing-valve linear leak conductance [m^3/(s Pa)]
    CA_tv_leak: float  #: C_d A of a damaged travelling-valve seat [m^2]
    CA_sv_leak: float  #: C_d A of a damaged standing-valve seat [m^2]
    c_tub: float     #: barrel rise per Pa of chamber pressure drop (unanchored tubing) [m/Pa]
    tau_q: float     #: closed chamber quasi-static below this relaxation time [s]
    CA_sv: float     #: C_d * A of the standing valve [m^2]
    CA_tv: float     #: C_d * A of the travelling valve [m^2]
    rho: float       #: liquid density [kg/m^3]
    K_L: float       #: effective liquid bulk modulus [Pa]
    n_poly: float    #: polytropic exponent of the gas [-]
    alpha_free: float  #: free-gas volume fraction entering with the liquid [-]
    P_min: float     #: floor of the chamber pressure (vapour pressure, gauge) [Pa]
    P_atm: float     #: atmospheric pressure, gauge -> absolute for the gas law [Pa]
    R_tub: float = 0.0  #: laminar tubing friction above the rising plunger, dP per v_pl [Pa s/m]


@dataclass(frozen=True)
class PumpParams:
    """Downhole pump (barrel, plunger, standing and travelling valves).

    Parameters
    ----------
    plunger_diameter_m : float  D_pl [m].
    plunger_length_m : float  L_p, sealing length [m].
    plunger_clearance_m : float  delta, radial plunger-barrel gap, Eq. (1.23) [m].
    bottom_spacing_m : float  Travel below the static bottom position before the
        plunger hits the standing valve cage ("hitting bottom" when too small) [m].
    top_spacing_m : float  Travel above the plunger's static top position (polished rod at
        the top of its stroke, rods stretched by the full fluid load) before the plunger
        hits the top of the barrel ("hitting top" when too small) [m].
    cage_volume_m3 : float  Unswept volume left in the chamber when the plunger
        touches the bottom stop [m^3].
    sv_seat_diameter_m, tv_seat_diameter_m : float  Valve seat bores [m].
    valve_discharge_coefficient : float  C_d of both valves [-].
    tv_leak_conductance_m3sPa, sv_leak_conductance_m3sPa : float
        Linear leakage of a valve, Q = k dP [m^3/(s Pa)].
    tv_leak_area_m2, sv_leak_area_m2 : float
        Effective area C_d A of a damaged (cut, washed-out) valve seat: orifice leak
        ``Q = C_d A sqrt(2 dP / rho)`` (fault states) [m^2].
    plunger_eccentricity : float
        e in the slippage factor (1 + 1.5 e^2) of an eccentric plunger, 0 concentric,
        1 touching the barrel [-].
    free_gas_fraction : float  Volume fraction of free gas at pump intake conditions [-].
    polytropic_exponent : float  n of Eqs. (1.23)-(1.24) [-].
    liquid_bulk_modulus_Pa : float  Effective bulk modulus of liquid+barrel [Pa].
    contact_stiffness_Nm : float  Stiffness of the stops [N/m].
    contact_damping_Nsm : float  Damping of the stops (impact) [N s/m].
    unanchored_tubing_length_m : float  Length of tubing free to stretch above the pump
        (0: anchored at the pump) [m].

    ``bottom_spacing_m`` and ``top_spacing_m`` may be negative down to -1 m: the stop then
    sits inside the plunger's static travel (interference, "hitting" states).
    """

    plunger_diameter_m: float = 0.05715
    plunger_length_m: float = 1.22
    plunger_clearance_m: float = 4e-5
    bottom_spacing_m: float = 0.3
    top_spacing_m: float = 1.0
    cage_volume_m3: float = 1.5e-4
    sv_seat_diameter_m: float = 0.030
    tv_seat_diameter_m: float = 0.027
    valve_discharge_coefficient: float = 0.8
    tv_leak_conductance_m3sPa: float = 0.0
    sv_leak_conductance_m3sPa: float = 0.0
    free_gas_fraction: float = 0.0
    polytropic_exponent: float = 1.2
    liquid_bulk_modulus_Pa: float = 1.2e9
    contact_stiffness_Nm: float = 1e7
    tv_leak_area_m2: float = 0.0
    sv_leak_area_m2: float = 0.0
    plunger_eccentricity: float = 0.0
    contact_damping_Nsm: float = 2e4
    unanchored_tubing_length_m: float = 0.0

    def __post_init__(self):
        p = "pump."
        check_range(p + "plunger_diameter_m", self.plunger_diameter_m, 0.02, 0.15, unit="m")
        check_range(p + "plunger_length_m", self.plunger_length_m, 0.1, 10.0, unit="m")
        check_range(p + "plunger_clearance_m", self.plunger_clearance_m, 0.0, 1e-3, unit="m")
        check_range(p + "bottom_spacing_m", self.bottom_spacing_m, -1.0, 10.0, unit="m")
        check_range(p + "top_spacing_m", self.top_spacing_m, -1.0, 20.0, unit="m")
        check_range(p + "cage_volume_m3", self.cage_volume_m3, 1e-6, 0.1, unit="m^3")
        for seat in ("sv_seat_diameter_m", "tv_seat_diameter_m"):
            d = check_range(p + seat, getattr(self, seat), 0.005, 0.15, unit="m")
            if d > self.plunger_diameter_m:
                raise ParameterError(
                    f"pump.plunger_diameter_m = {self.plunger_diameter_m:g} m is smaller than "
                    f"pump.{seat} = {d:g} m; the valve seats must fit the plunger: allowed "
                    f"range [{d:g}, 0.15] m, or set pump.{seat} smaller as well")
        check_range(p + "valve_discharge_coefficient", self.valve_discharge_coefficient, 0.1, 1.0)
        # 1e-10 m^3/(s Pa) leaks 1e-3 m^3/s at 10 MPa: several times a pump's displacement
        check_range(p + "tv_leak_conductance_m3sPa", self.tv_leak_conductance_m3sPa, 0.0, 1e-10,
                    unit="m^3/(s Pa)")
        check_range(p + "sv_leak_conductance_m3sPa", self.sv_leak_conductance_m3sPa, 0.0, 1e-10,
                    unit="m^3/(s Pa)")
        check_range(p + "free_gas_fraction", self.free_gas_fraction, 0.0, 0.95)
        check_range(p + "polytropic_exponent", self.polytropic_exponent, 1.0, 1.67)
        check_range(p + "liquid_bulk_modulus_Pa", self.liquid_bulk_modulus_Pa, 1e7, 1e10,
                    unit="Pa")
        check_range(p + "contact_stiffness_Nm", self.contact_stiffness_Nm, 1e4, 1e9, unit="N/m")
        # a seat washed out to the full seat bore is the largest physical leak
        check_range(p + "tv_leak_area_m2", self.tv_leak_area_m2, 0.0,
                    math.pi * self.tv_seat_diameter_m**2 / 4.0, unit="m^2")
        check_range(p + "sv_leak_area_m2", self.sv_leak_area_m2, 0.0,
                    math.pi * self.sv_seat_diameter_m**2 / 4.0, unit="m^2")
        check_range(p + "plunger_eccentricity", self.plunger_eccentricity, 0.0, 1.0)
        check_range(p + "contact_damping_Nsm", self.contact_damping_Nsm, 0.0, 1e7, unit="N s/m")
        check_range(p + "unanchored_tubing_length_m", self.unanchored_tubing_length_m, 0.0,
                    6000.0, unit="m")

    @property
    def plunger_area_m2(self) -> float:
        return math.pi * self.plunger_diameter_m**2 / 4.0

    def to_nt(self, viscosity_Pas: float, density_kgm3: float, top_reference_m: float,
              tubing_wall_area_m2: float = 0.0, tau_q: float = 0.0,
              tubing_friction_Pasm: float = 0.0) -> PumpNT:
        """Numba parameters.

        ``top_reference_m`` is the static top plunger position [m]; ``tubing_wall_area_m2``
        the steel cross-section of the tubing (for ``unanchored_tubing_length_m``) [m^2];
        ``tau_q`` the quasi-static relaxation time of the closed chamber [s]
        (0: always integrate the chamber pressure); ``tubing_friction_Pasm`` the laminar
        friction of the liquid column the rising plunger lifts, per plunger speed
        (:func:`tubing_friction_coefficient`) [Pa s/m].
        """
        A = self.plunger_area_m2
        d = self.plunger_clearance_m
        k_pb = (math.pi * self.plunger_diameter_m * d**3 * (1.0 + 1.5 * self.plunger_eccentricity**2)
                / (12.0 * viscosity_Pas * self.plunger_length_m))
        cd = self.valve_discharge_coefficient
        c_tub = 0.0
        if self.unanchored_tubing_length_m > 0.0:
            if tubing_wall_area_m2 <= 0.0:
                raise ParameterError("pump.unanchored_tubing_length_m needs the tubing wall area")
            c_tub = A * self.unanchored_tubing_length_m / (E_STEEL * tubing_wall_area_m2)
        x_top = top_reference_m + self.top_spacing_m
        if x_top <= -self.bottom_spacing_m + 0.1:
            raise ParameterError(
                f"pump.top_spacing_m = {self.top_spacing_m:g} m puts the top stop below the bottom "
                f"stop (pump.bottom_spacing_m = {self.bottom_spacing_m:g} m); allowed range "
                f"[{-self.bottom_spacing_m + 0.1 - top_reference_m:.3g}, 20] m")
        return PumpNT(
            A_pl=A, D_pl=self.plunger_diameter_m,
            V_0=self.cage_volume_m3 + A * self.bottom_spacing_m,
            x_bottom=-self.bottom_spacing_m, x_top=x_top,
            k_contact=self.contact_stiffness_Nm, c_contact=self.contact_damping_Nsm,
            k_pb=k_pb, a_couette=math.pi * self.plunger_diameter_m * d / 2.0,
            k_tv_leak=self.tv_leak_conductance_m3sPa,
            k_sv_leak=self.sv_leak_conductance_m3sPa,
            CA_tv_leak=self.tv_leak_area_m2, CA_sv_leak=self.sv_leak_area_m2,
            c_tub=c_tub, tau_q=tau_q,
            CA_sv=cd * math.pi * self.sv_seat_diameter_m**2 / 4.0,
            CA_tv=cd * math.pi * self.tv_seat_diameter_m**2 / 4.0,
            rho=density_kgm3, K_L=self.liquid_bulk_modulus_Pa, n_poly=self.polytropic_exponent,
            alpha_free=self.free_gas_fraction, P_min=-P_ATM + 3e3, P_atm=P_ATM,
            R_tub=float(tubing_friction_Pasm),
        )


def tubing_friction_coefficient(tapers, tubing_inner_diameter_m: float, viscosity_Pas: float,
                                plunger_area_m2: float) -> float:
    """Laminar friction of the liquid column lifted by the plunger, as ``dP = R v_pl`` on the
    plunger area [Pa s/m]: ``A_pl R v`` is the viscous force of the rising column on the rods
    and plunger beyond the rods' Couette drag (which the rod damping already carries,
    :func:`rodpump.simulator.rod_string.couette_damping_factor`).

    On the upstroke the plunger pushes ``Q = (A_pl - A_r) v`` up the rod-tubing annulus of
    each taper (the rods leave the tubing at the stuffing box) while the rods move up with
    it.  Concentric annulus, tubing radius ``R`` still, rod radius ``r`` moving at ``v``
    (Poiseuille plus Couette, Bird, Stewart and Lightfoot, annular flow):

        Q = pi dP/(8 mu L) B + a_c v,   B = R^4 - r^4 - (R^2 - r^2)^2 / ln(R/r),
        a_c = pi [(R^2 - r^2) / (2 ln(R/r)) - r^2]   (the Couette flux per speed [m^2]),

    so ``dP = 8 mu L (A_pl - A_r - a_c) v / (pi B)`` [Pa] acts on the plunger's top face
    ``A_pl - A_r`` [m^2], and the pressure-driven flow, faster than the rods at their
    surface, lowers the rods' drag from the Couette value ``2 pi mu L v / ln(R/r)`` [N] by
    ``a_c dP``.  The force beyond the Couette drag is therefore

        F = (A_pl - A_r - a_c) dP = 8 mu L (A_pl - A_r - a_c)^2 v / (pi B)  [N],

    the column's extra dissipation over the Couette flow (never negative: Couette flow is
    the least dissipating flow at the given wall speeds), and ``R = F / (A_pl v)`` summed
    over the tapers.  (The previous form applied the full ``dP`` for ``Q = A_pl v`` to
    ``A_pl`` on top of the Couette drag: two to three times this force for plungers of
    1.5 in and larger.)  It raises the upstroke load of viscous oil in proportion to the
    plunger speed (the bulging upper line of a heavy-oil card).

    On the downstroke the falling rods displace ``A_r v`` up the annulus against their own
    Couette flux; the same closed form gives ``8 mu L (A_r + a_c)^2 v / (pi B)`` beyond the
    Couette drag (:func:`tubing_downstroke_friction_N_s_m`), which the kernel does not
    apply: the rods' downstroke drag is their Couette damping only.
    """
    return sum(_annulus_extra(t, tubing_inner_diameter_m, viscosity_Pas, plunger_area_m2, True)
               for t in tapers) / plunger_area_m2


def tubing_downstroke_friction_N_s_m(tapers, tubing_inner_diameter_m: float,
                                     viscosity_Pas: float) -> float:
    """Viscous force per rod speed of the falling rods beyond their Couette drag [N s/m].

    With the travelling valve open the rods entering the tubing push ``A_r v`` up each
    taper's annulus; by :func:`tubing_friction_coefficient`'s closed form the force is
    ``8 mu L (A_r + a_c)^2 / (pi B)`` per speed.  Reported (docs/validation.md), not applied
    by the kernel.
    """
    return sum(_annulus_extra(t, tubing_inner_diameter_m, viscosity_Pas, 0.0, False)
               for t in tapers)


def _annulus_extra(t, tubing_inner_diameter_m, viscosity_Pas, plunger_area_m2, up):
    """One taper's column force beyond the Couette drag per speed, up- or downstroke [N s/m]."""
    Rt = tubing_inner_diameter_m / 2.0
    r = t.diameter_m / 2.0
    if r >= Rt:
        raise ParameterError(
            f"wellbore.tubing_inner_diameter_m = {tubing_inner_diameter_m:g} m must be "
            f"larger than the rod diameter {t.diameter_m:g} m")
    ln = math.log(Rt / r)
    B = Rt**4 - r**4 - (Rt * Rt - r * r) ** 2 / ln
    a_c = math.pi * ((Rt * Rt - r * r) / (2.0 * ln) - r * r)
    A_r = math.pi * r * r
    m = (plunger_area_m2 - A_r - a_c) if up else (A_r + a_c)
    return 8.0 * viscosity_Pas * t.length_m * m * m / (math.pi * B)



def compression_travel(gas_volume_top_m3: float, p_top_Pa: float, p_Pa: float,
                       polytropic_exponent: float, plunger_area_m2: float) -> float:
    """Plunger travel down from the top of the stroke until the closed chamber reaches the
    pressure ``p_Pa`` [m] (closed form of an ideal pump: valves shut, no leaks, liquid
    incompressible, rigid barrel).

    The chamber's gas, ``gas_volume_top_m3`` [m^3] at the absolute pressure ``p_top_Pa``
    [Pa] when the plunger starts down, follows the polytrope ``p V^n = const``
    (``polytropic_exponent`` n [-]), so it is at ``p_Pa`` [Pa, absolute] when the plunger
    has swept ``V_g,top (1 - (p_top / p)^(1/n))``, divided by ``plunger_area_m2`` [m^2].
    With ``p = P_d + P_atm`` it is where the travelling valve opens (the knock of a fluid
    pound, the late opening of gas interference); between the pressures at 90 % and 10 % of
    the fluid load it is the width of the load drop, set by the compression ratio
    ``(P_d + P_atm) / p_top``: steep at a large ratio (low-pressure gas), gradual at a small
    one (a submerged gassy pump).
    """
    if p_Pa <= p_top_Pa or gas_volume_top_m3 <= 0.0:
        return 0.0
    return (gas_volume_top_m3 * (1.0 - (p_top_Pa / p_Pa) ** (1.0 / polytropic_exponent))
            / plunger_area_m2)


@numba.njit(cache=True, error_model='numpy')
def plunger_load(P, P_d, pp):
    """Fluid load on the plunger, Eq. (1.22) [N] (downward positive).

    ``F_pl = A_pl (P_d - P)``.  The ``A_r P_d`` term of Eq. (1.22) is the buoyancy of
    the rods plus the wellhead pressure pushing the polished rod out; rodpump applies
    buoyancy along every taper (exact for tapered strings) and ``P_wh A_pr`` at the
    polished rod, so it is not repeated here.
    """
    return pp.A_pl * (P_d - P)


@numba.njit(cache=True, error_model='numpy')
def valve_pressure_drop(Q, CA, rho):
    """Orifice pressure loss of an open valve, ``rho/2 (Q/(C_d A))^2`` [Pa] (Table 3's dP)."""
    return 0.5 * rho * (Q / CA) ** 2


@numba.njit(cache=True, error_model='numpy')
def chamber_volume(x_pl, pp):
    """Chamber volume ``V_0 + A_pl x_pl`` [m^3] (x_pl plunger position relative to barrel)."""
    return pp.V_0 + pp.A_pl * x_pl


@numba.njit(cache=True, error_model='numpy')
def gas_volume(P, G, pp):
    """Free-gas volume ``G p^(-1/n)`` [m^3], p absolute (polytropic, Eqs. (1.23)-(1.24))."""
    if G <= 0.0:
        return 0.0
    return G * absolute_pressure(P, pp) ** (-1.0 / pp.n_poly)


@numba.njit(cache=True, error_model='numpy')
def absolute_pressure(P, pp):
    """Absolute pressure for the gas law, ``P + P_atm`` floored at 1 kPa [Pa]."""
    p = P + pp.P_atm
    return p if p > P_ABS_FLOOR else P_ABS_FLOOR


@numba.njit(cache=True, error_model='numpy')
def orifice_flow(dP, CA, rho):
    """Leak through a damaged seat: ``C_d A sqrt(2/rho) dP / (dP^2 + dP_l^2)^(1/4)`` [m^3/s].

    The orifice law ``C_d A sqrt(2 |dP| / rho)`` for ``|dP| >> dP_l`` (``DP_LAMINAR``),
    linear (laminar) through zero; positive in the direction of ``dP`` [Pa].
    """
    if CA <= 0.0:
        return 0.0
    return CA * math.sqrt(2.0 / rho) * dP / (dP * dP + DP_LAMINAR * DP_LAMINAR) ** 0.25


@numba.njit(cache=True, error_model='numpy')
def orifice_conductance(dP, CA, rho):
    """``d orifice_flow / d dP`` [m^3/(s Pa)]."""
    if CA <= 0.0:
        return 0.0
    s = dP * dP + DP_LAMINAR * DP_LAMINAR
    return CA * math.sqrt(2.0 / rho) * (0.5 * dP * dP + DP_LAMINAR * DP_LAMINAR) * s ** -1.25


@numba.njit(cache=True, error_model='numpy')
def slippage_flow(dP, v_pl, pp):
    """Plunger-barrel slippage into the chamber [m^3/s]: Poiseuille flow of the eccentric
    annulus, Eq. (1.23)'s ``pi D delta^3 / (12 mu L_p)`` times ``(1 + 1.5 e^2)``, driven by
    ``dP = P_d - P``, less the Couette drag ``pi D delta v_pl / 2`` of the moving plunger."""
    return pp.k_pb * dP - pp.a_couette * v_pl


@numba.njit(cache=True, error_model='numpy')
def tubing_leak_in(P, P_d, v_pl, pp):
    """Leakage from the tubing into the chamber: slippage plus the travelling valve [m^3/s]."""
    dP = P_d - P
    return (slippage_flow(dP, v_pl, pp) + pp.k_tv_leak * dP
            + orifice_flow(dP, pp.CA_tv_leak, pp.rho))


@numba.njit(cache=True, error_model='numpy')
def intake_leak_in(P, P_in, pp):
    """Leakage from the intake into the chamber through the standing valve (negative when
    ``P > P_in``: the chamber bleeds to the annulus) [m^3/s]."""
    dP = P_in - P
    return pp.k_sv_leak * dP + orifice_flow(dP, pp.CA_sv_leak, pp.rho)


@numba.njit(cache=True, error_model='numpy')
def leak_inflow(P, P_d, P_in, pp, v_pl=0.0):
    """Total leakage into the chamber [m^3/s] (slippage, travelling and standing valve)."""
    return tubing_leak_in(P, P_d, v_pl, pp) + intake_leak_in(P, P_in, pp)


@numba.njit(cache=True, error_model='numpy')
def leak_conductance(P, P_d, P_in, pp):
    """``-d leak_inflow / dP`` [m^3/(s Pa)] (> 0)."""
    return (pp.k_pb + pp.k_tv_leak + pp.k_sv_leak
            + orifice_conductance(P_d - P, pp.CA_tv_leak, pp.rho)
            + orifice_conductance(P_in - P, pp.CA_sv_leak, pp.rho))


@numba.njit(cache=True, error_model='numpy')
def chamber_capacitance(P, G, x_pl, pp):
    """``dV/dP`` of the closed chamber: liquid, gas (polytropic) and the tubing stretch of an
    unanchored barrel [m^3/Pa]."""
    V_ch = chamber_volume(x_pl, pp)
    V_g = gas_volume(P, G, pp)
    V_L = V_ch - V_g
    if V_L < 0.0:
        V_L = 0.0
    return V_L / pp.K_L + V_g / (pp.n_poly * absolute_pressure(P, pp)) + pp.A_pl * pp.c_tub


@numba.njit(cache=True, error_model='numpy')
def closed_is_quasi_static(P, G, x_pl, P_d, P_in, pp):
    """True when the closed chamber relaxes to its leak balance faster than ``tau_q``."""
    if pp.tau_q <= 0.0:
        return False
    return closed_is_quasi_static_C(chamber_capacitance(P, G, x_pl, pp), P, P_d, P_in, pp)


@numba.njit(cache=True, error_model='numpy')
def closed_is_quasi_static_C(C, P, P_d, P_in, pp):
    """:func:`closed_is_quasi_static` with the chamber capacitance ``C`` [m^3/Pa] given."""
    if pp.tau_q <= 0.0:
        return False
    Gl = leak_conductance(P, P_d, P_in, pp)
    return C < pp.tau_q * Gl


@numba.njit(cache=True, error_model='numpy')
def closed_balance_pressure(v_pl, P_d, P_in, pp):
    """Quasi-static chamber pressure with both valves shut: the root of
    ``leak_inflow(P) = A_pl v_pl`` in ``[P_in, P_d]`` [Pa] (clamped to the interval, where
    a valve opens).  Illinois regula falsi (the function is monotone in P)."""
    q = pp.A_pl * v_pl
    lo = P_in
    hi = P_d
    f_lo = leak_inflow(lo, P_d, P_in, pp, v_pl) - q
    if f_lo <= 0.0:
        return lo
    f_hi = leak_inflow(hi, P_d, P_in, pp, v_pl) - q
    if f_hi >= 0.0:
        return hi
    for _ in range(80):
        mid = hi - f_hi * (hi - lo) / (f_hi - f_lo)
        if not (lo < mid < hi):
            mid = 0.5 * (lo + hi)
        f_m = leak_inflow(mid, P_d, P_in, pp, v_pl) - q
        if f_m > 0.0:
            lo = mid
            f_lo = f_m
            f_hi *= 0.5
        else:
            hi = mid
            f_hi = f_m
            f_lo *= 0.5
        if hi - lo < 1.0:
            break
    return 0.5 * (lo + hi)


@numba.njit(cache=True, error_model='numpy')
def closed_chamber_dPdt(P, G, x_pl, v_pl, P_d, P_in, pp):
    """Pump-pressure rate with both valves closed, Eqs. (1.23)-(1.24) [Pa/s]
    (``x_pl`` relative to the barrel)."""
    return closed_chamber_dPdt_C(chamber_capacitance(P, G, x_pl, pp), P, v_pl, P_d, P_in, pp)


@numba.njit(cache=True, error_model='numpy')
def closed_chamber_dPdt_C(C, P, v_pl, P_d, P_in, pp):
    """:func:`closed_chamber_dPdt` with the chamber capacitance ``C`` [m^3/Pa] given."""
    return (leak_inflow(P, P_d, P_in, pp, v_pl) - pp.A_pl * v_pl) / C


@numba.njit(cache=True, error_model='numpy')
def suction_flow(v_pl, P, P_d, P_in, pp):
    """Flow through the open standing valve, the plunger displacement rate not
    supplied by leakage from the tubing [m^3/s]."""
    return pp.A_pl * v_pl - tubing_leak_in(P, P_d, v_pl, pp)


@numba.njit(cache=True, error_model='numpy')
def discharge_flow(v_pl, P, P_d, P_in, pp):
    """Flow out through the open travelling valve [m^3/s]."""
    return -pp.A_pl * v_pl + intake_leak_in(P, P_in, pp) + tubing_leak_in(P, P_d, v_pl, pp)


@numba.njit(cache=True, error_model='numpy')
def suction_pressure(v_pl, P_d, P_in, pp):
    """Chamber pressure with the standing valve open: ``P_s - dP_s`` (Table 3) [Pa]."""
    P = P_in
    for _ in range(2):  # leakage depends weakly on P; two fixed-point passes suffice
        Q = suction_flow(v_pl, P, P_d, P_in, pp)
        if Q < 0.0:
            Q = 0.0
        P = P_in - valve_pressure_drop(Q, pp.CA_sv, pp.rho)
        if P < pp.P_min:
            P = pp.P_min
    return P


@numba.njit(cache=True, error_model='numpy')
def discharge_pressure_chamber(v_pl, P_d, P_in, pp):
    """Chamber pressure with the travelling valve open: ``P_d + dP_d`` [Pa].

    (Table 3 writes ``P_d - dP_d``; the chamber must be above the discharge pressure
    to push liquid through the valve, so the loss adds.)
    """
    Q = discharge_flow(v_pl, P_d, P_d, P_in, pp)
    if Q < 0.0:
        Q = 0.0
    return P_d + valve_pressure_drop(Q, pp.CA_tv, pp.rho)


@numba.njit(cache=True, error_model='numpy')
def flowing_flows(v_pl, P_d, P_in, pp):
    """Both valves open: the well flows through the pump (``P_in > P_d``).

    The liquid passes the standing valve, the chamber and the travelling valve in series
    while the plunger sweeps ``q = A_pl v_pl``; incompressible chamber, leak paths short-
    circuited by the open valves:

        Q_sv - Q_tv = q,   P = P_in - k_s Q_sv^2 = P_d + k_t Q_tv^2,

    with the orifice losses ``k = rho / (2 (C_d A)^2)`` of Table 3.  Eliminating ``P``:
    ``k_s Q_sv^2 + k_t (Q_sv - q)^2 = P_in - P_d``, whose root with ``Q_sv >= q`` is

        Q_sv = (k_t q + sqrt((k_s + k_t) dP - k_s k_t q^2)) / (k_s + k_t).

    The plunger load ``A_pl (P_d - P)`` is then small and negative (the chamber is a little
    above the discharge pressure).

    Returns
    -------
    (float, float, float)
        Chamber pressure P [Pa], standing-valve flow Q_sv and travelling-valve flow Q_tv
        [m^3/s].  When the mode cannot hold (``P_in <= P_d`` or the plunger outruns the
        flow) the flow of the valve that must close is returned negative (the switching
        function of the mode).
    """
    q = pp.A_pl * v_pl
    ks = 0.5 * pp.rho / (pp.CA_sv * pp.CA_sv)
    kt = 0.5 * pp.rho / (pp.CA_tv * pp.CA_tv)
    dP = P_in - P_d
    disc = (ks + kt) * dP - ks * kt * q * q
    if disc < 0.0:
        # the pressure difference cannot push the swept flow through both valves: the valve
        # on the side the plunger pulls from closes (upstroke: the TV; downstroke: the SV)
        if q > 0.0:
            return P_in - ks * q * q, q, -1e-12 - abs(dP) * 1e-12
        return P_d + kt * q * q, -1e-12 - abs(dP) * 1e-12, -q
    Q_sv = (kt * q + math.sqrt(disc)) / (ks + kt)
    Q_tv = Q_sv - q
    return P_in - ks * Q_sv * Q_sv, Q_sv, Q_tv


@numba.njit(cache=True, error_model='numpy')
def stop_force(x_pl, v_pl, pp):
    """Contact force of the barrel stops on the plunger, upward positive [N]
    (plunger hitting bottom at ``x_bottom`` or top at ``x_top``)."""
    if x_pl < pp.x_bottom:
        pen = pp.x_bottom - x_pl
        f = pp.k_contact * pen - pp.c_contact * v_pl
        return f if f > 0.0 else 0.0
    if x_pl > pp.x_top:
        pen = x_pl - pp.x_top
        f = -pp.k_contact * pen - pp.c_contact * v_pl
        return f if f < 0.0 else 0.0
    return 0.0
