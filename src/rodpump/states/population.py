"""Random, realistic, reproducible well configurations (the training population).

:func:`sample_well` draws one complete installation from a sampling plan over real
well configurations, reproducible from ``(seed, index)``:

* pump depth 300-3000 m, log-normal around 1200 m (most beam-pumped wells are
  500-2500 m deep);
* a gross liquid rate (log-normal, median 25 m^3/d) that sets the API pump bore
  (1.06-3.75 in): the smallest bore that lifts it at the drawn stroke and speed with a
  design volumetric efficiency of 0.8, within a full-column fluid load of 20-80 kN;
* rod-tubing Coulomb friction 0-2 % of the rod weight, 3-12 % in the deviated wells
  (:data:`DEVIATED_SHARE`); plunger-barrel friction 20-200 lbf and stuffing-box friction
  50-250 lbf, log-uniform (:data:`PLUNGER_FRICTION_RANGE_LBF`);
* API rod strings by rod number (``76`` = 7/8 over 3/4 in, ``86`` = 1, 7/8, 3/4 in, ...),
  taper lengths by the equal-top-stress rule of API RP 11L, rod weights with couplings,
  a top taper of at least 3/4 in and no 1/2 in rods; designed for the pumped-off fluid
  column by the modified Goodman diagram of API RP 11BR
  (:func:`goodman_allowable_stress`) with the well's service factor (brine above 50 %
  water cut: 0.65-0.9); the string is the lightest whose Goodman loading is at or below a
  drawn 50-100 % (grade D, or high-strength rods where no grade D string passes);
  1.25 or 1.5 in sinker bars at the bottom (3-12 % of the length) of 40 % of the steel
  strings on pumps of 1.5 in and larger;
  in about one of seven wells deeper than 900 m (a fifth drawn, some refused by the
  stretch check; a separate random stream) a fibreglass-steel string with sinker bars
  instead (:func:`fibreglass_steel_string`: E 48-55 GPa, 2000-2500 kg/m^3), run at
  0.15-0.30 of its own first mode (:func:`first_mode_spm`) and spaced for its overtravel;
* conventional units of the API 11E stroke range 36-192 in (0.9-4.9 m), strokes drawn
  log-normal around 110 in (longer on deeper wells), geometrically similar to a
  catalogue C-320D-256-120 sheet with the A/C proportion drawn in 0.8-1.8 (CYJ-type
  beam units to long-front-arm API units) and P/C in 1.0-1.55;
* a quarter of long-stroke slow units (144-192 in) on wells of 600 m and deeper, a fifth
  of Mark II units (class III, :func:`mark_ii_geometry`) on wells of 900 m and deeper,
  about a tenth of air-balanced long-stroke units (144-240 in,
  :func:`air_balanced_geometry`, :func:`air_balanced_masses`) on the others of 900 m and
  deeper;
* no design whose polished rod could go into compression (:data:`MIN_LOAD_MARGIN`), no
  static rod stretch above 0.3 of the stroke;
* 1.5-12 SPM from a frequency ratio ``N / N_0`` drawn log-normal (median 0.06, sigma 0.5,
  0.02-0.30, ``N_0 = a / 4L``), capped by the unit's own peak polished-rod acceleration
  (:data:`PEAK_ACCEL_MAX_G` 0.165 g: ``S N^2 / 70500 <= 0.12`` on the reference
  conventional unit, S in in);
* oil of 15-45 API with 0-98 % water cut, viscosity from Beggs-Robinson dead oil and an
  emulsion factor; linear PI or Vogel IPR set so that the normal well has a dynamic fluid
  level 30-1000 m above the pump (log-uniform, at most 0.7 of the depth), and a reservoir
  pressure below the discharge pressure; the inflow there is 1.0-1.1 x the displacement
  with the plunger overtravel (so a normal well is never pumped off);
* a tubing head pressure of 0.2-1.2 MPa (30-175 psi, :data:`WELLHEAD_PRESSURE_RANGE_PA`);
* free gas at the intake only in the gassy wells (a fifth, 0.5-3 % past the gas anchor,
  drawn from their own random stream; gas interference starts at 5 %);
* Gibbs damping factor 0.05-0.2, log-uniform (the middle of the range reported between
  Gibbs' design value and field fits) at 1200 m, scaled with the string length (a
  constant damping coefficient per unit rod mass, 0.02-0.4) plus the Couette drag of the well's liquid on the
  rods (:func:`rodpump.simulator.rod_string.couette_damping_factor`); normal wells keep a
  viscosity below 0.045 Pa s (heavier oils are the ``heavy_oil`` state);
* a motor sized for the quasi-static load (RMS and peak gearbox torque, the pumped-off
  fluid load, and a parted string under 1.4 x rated torque) and scaled in per
  unit from the dissertation's 30 kW motor, 4-12 poles and 50/60 Hz, belt and reducer
  ratios giving the SPM;
* counterweight set so that the quasi-static up- and downstroke gearbox torque peaks are
  equal, then perturbed (imbalance spread of about 8 %, as found on real fields).

Everything is SI inside; API sizes are written in inches and converted with
:mod:`rodpump.units`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from rodpump.errors import ParameterError, as_number
from rodpump.simulator.motor import MotorParams, rated_point, seed_motor_params
from rodpump.simulator.pump import PumpParams
from rodpump.simulator.pumping_unit import UnitGeometry, UnitMasses, unit_state
from rodpump.simulator.reservoir import ReservoirParams
from rodpump.simulator.rod_string import RodStringParams, RodTaper, couette_damping_factor
from rodpump.simulator.supply import GridSupply
from rodpump.simulator.transmission import TransmissionParams
from rodpump.simulator.well import (
    FluidParams,
    SimulationSettings,
    WellboreParams,
    WellParams,
)
from rodpump.units import parse_quantity

G = 9.80665
IN = parse_quantity("1 in", "length", "m")
FT = parse_quantity("1 ft", "length", "m")
LBF = parse_quantity("1 lb", "force", "N")
PSI = parse_quantity("1 psi", "pressure", "Pa")

#: API pump bores [in]
PUMP_BORES_IN = (1.06, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.25, 3.75)
#: API rod sizes in eighths of an inch -> weight in air with couplings [lb/ft] (API RP 11L)
ROD_WEIGHT_LB_FT = {4: 0.726, 5: 1.135, 6: 1.634, 7: 2.224, 8: 2.904, 9: 3.676}
#: API rod numbers considered (largest and smallest size in eighths), lightest first
ROD_NUMBERS = (44, 54, 55, 64, 65, 66, 75, 76, 77, 85, 86, 87, 88, 96, 97, 98, 99)
#: rod numbers drawn in the population: a top taper of at least 3/4 in and no 1/2 in rods
#: (lighter strings float on the downstroke and buckle; 5/8 in rods are run as the bottom
#: taper of 65/66 and heavier strings)
POPULATION_ROD_NUMBERS = tuple(rn for rn in ROD_NUMBERS if rn // 10 >= 6 and rn % 10 >= 5)
#: API 11E conventional unit strokes [in]
STROKES_IN = (36, 42, 48, 54, 64, 74, 86, 100, 120, 144, 168, 192)
#: standard motor ratings [kW]
MOTOR_KW = (3.7, 5.5, 7.5, 11.0, 15.0, 18.5, 22.0, 30.0, 37.0, 45.0, 55.0, 75.0, 90.0, 110.0,
            132.0, 160.0)
#: tubing (OD, ID) [in] and the casing ID [in] it usually sits in
TUBING = {"2-3/8": (2.375, 1.995, 4.892), "2-7/8": (2.875, 2.441, 4.950),
          "3-1/2": (3.5, 2.992, 6.366), "4-1/2": (4.5, 3.958, 6.276)}
#: the C-320D-256-120 sheet the unit geometries are scaled from [in]
_API_REF = dict(A=155.00, C=111.06, I=111.02, K=175.55, P=132.01, R=42.01)
_API_REF_STROKE_IN = 121.1


#: share of long-stroke slow units (144-192 in strokes) in the population
LONG_STROKE_SHARE = 0.25
#: conventional strokes: log-normal weights over STROKES_IN around this median [in] (about
#: 3 m; CYJ units of 3 and 4.2-5 m strokes and API 86-144 in units are the common sizes)
#: and spread [-], shifted by DEPTH_STROKE_SHIFT (ln units) from 300 m to 3000 m
STROKE_MEDIAN_IN, STROKE_SIGMA, DEPTH_STROKE_SHIFT = 110.0, 0.35, 0.5
#: gross liquid rate of a population well (sets the pump bore): log-normal median [m^3/d],
#: spread [-] and bounds [m^3/d]
PRODUCTION_MEDIAN_M3D, PRODUCTION_SIGMA, PRODUCTION_RANGE_M3D = 25.0, 0.9, (2.0, 300.0)
#: pump depth: log-normal median [m] and spread [-], within DEPTH_RANGE_M
DEPTH_MEDIAN_M, DEPTH_SIGMA, DEPTH_RANGE_M = 1200.0, 0.5, (300.0, 3000.0)
#: largest peak-acceleration factor S N^2 / 70500 (S in in, N in SPM) [-]
ACCEL_FACTOR_MAX = 0.12
#: largest peak polished-rod acceleration of the unit's own kinematics, in g [-]: the cap
#: above on the reference conventional unit (A/C 1.40, whose peak acceleration is 1.37 x the
#: harmonic S/2 omega^2 that S N^2 / 70500 measures); short-front-arm units (A/C 0.8: 1.9 x)
#: and Mark II units (1.5 x) take a lower S N^2 / 70500 accordingly
PEAK_ACCEL_MAX_G = 0.165
#: frequency ratio N / N_0 of the population: log-normal median and spread, bounds [-]
#: (median: the rods' first mode f_1 / N is the ripple frequency of a card's load lines, in
#: cycles per pumping cycle, f_1 about 1.1 N_0 on tapered strings; the real cards of
#: docs/validation.md "Real field cards" ripple 1.1-1.2 times the rate of the cards drawn at
#: a median 0.07 in most states)
NN0_MEDIAN, NN0_SIGMA, NN0_RANGE = 0.06, 0.5, (0.02, 0.30)
#: pumping speed bounds [1/min]
SPM_RANGE = (1.5, 12.0)
#: conventional unit proportions: front/rear arm ratio A/C and pitman ratio P/C, uniform
#: (API 11E catalogues and CYJ beam units span about 0.8-1.8 in A/C)
A_OVER_C_RANGE, P_OVER_C_RANGE = (0.8, 1.8), (1.0, 1.55)
#: API RP 11BR: minimum tensile strength of grade D rods [Pa] and the service factors
#: (non-corrosive 1.0; salt water 0.65-0.9)
ROD_TENSILE_PA = 115000.0 * PSI
#: rod grades tried in turn, with their minimum tensile strength [Pa]: grade D, then the
#: high-strength rods of deep wells (API 11B grade HD / special service, ~140 ksi)
ROD_GRADES = (("D", ROD_TENSILE_PA), ("HS", 140000.0 * PSI))
#: target Goodman loading of the rod string, uniform [-]: the string drawn is the lightest
#: whose loading is at or below it (rods are run at 50-100 % of the allowable range; larger
#: sizes are kept in stock and reused)
ROD_LOADING_RANGE = (0.5, 1.0)
#: normal-well submergence of the pump below the dynamic fluid level: log-uniform [m],
#: at most SUBMERGENCE_MAX_FRACTION of the depth
SUBMERGENCE_RANGE_M, SUBMERGENCE_MAX_FRACTION = (30.0, 1000.0), 0.7
#: largest liquid viscosity of a normal population well [Pa s] (below the heavy_oil state's
#: scale, 0.05-1.0 Pa s, so that the normal label never hides a heavy-oil well)
NORMAL_VISCOSITY_MAX = 0.045
#: share of fibreglass-steel strings among the wells deeper than FIBREGLASS_MIN_DEPTH_M
FIBREGLASS_SHARE = 0.2
FIBREGLASS_MIN_DEPTH_M = 900.0
#: quasi-static torque peak of a parted string allowed per rated motor torque [-]
PARTED_PEAK_PER_RATED = 1.4
#: largest static rod stretch under the fluid load, as a share of the polished-rod stroke
MAX_STRETCH_FRACTION = 0.3
#: the same for fibreglass strings (designed for plunger overtravel on the soft string)
MAX_STRETCH_FRACTION_FG = 0.45
#: frequency ratio of the fibreglass strings (to their own first mode) [-]
FIBREGLASS_NN0_RANGE = (0.15, 0.3)
#: Gibbs damping factor of the population (log-uniform; the Couette drag of the well's
#: liquid is added) [-]
DAMPING_RANGE = (0.05, 0.2)
#: the string length at which DAMPING_RANGE applies [m] (D grows with the length at a
#: constant damping coefficient per unit mass), and the bounds of the resulting factor [-]
DAMPING_REF_DEPTH_M, DAMPING_CLIP = 1200.0, (0.02, 0.4)
#: share of deviated or crooked wells, and their rod-tubing Coulomb friction as a share of
#: the rod weight in air (vertical wells: 0-2 %) [-]
DEVIATED_SHARE, DEVIATED_FRICTION_RANGE = 0.3, (0.03, 0.12)
#: share of gassy wells (free gas past the gas anchor), and their free-gas volume fraction
#: at the intake [-]; the other wells have none (the gas_interference state sets its own)
GASSY_WELL_SHARE, GASSY_FREE_GAS_RANGE = 0.2, (0.005, 0.03)
#: plunger-barrel and stuffing-box Coulomb friction of a population well, log-uniform [lbf]
#: (their own random stream).  Plunger: up to RODSTAR's 200 lbf default "when nothing
#: better is known" (a worn or sandy pump), down to the tens of lbf of a clean metal plunger
#: in its fit; stuffing box: 50-250 lbf, a well-adjusted packing, below the 100-500 lbf
#: measured on boxes with friction problems (Rowlan et al., SWPSC 2020).  Both were
#: 200 lbf on every well, which opened every card by 800 lbf: 0.2-0.5 of the buoyant
#: weight of the light strings of shallow wells.
PLUNGER_FRICTION_RANGE_LBF, STUFFING_BOX_FRICTION_RANGE_LBF = (20.0, 200.0), (50.0, 250.0)
#: tubing head (flowline back-) pressure of a population well, uniform [Pa]: 30-175 psi,
#: around the 100 psi of a field gathering line (the shared real well's tubing pressure);
#: it adds A_pl P_wh to the fluid load and takes A_pr P_wh off the polished rod (formerly
#: 0.3-2.0 MPa, 44-290 psi)
WELLHEAD_PRESSURE_RANGE_PA = (0.2e6, 1.2e6)
#: smallest (buoyant rod weight (1 - alpha) - friction) / fluid load of a design [-]
MIN_LOAD_MARGIN = 0.3
#: RP 11L sound speed of steel rods with couplings, N_0 = 245000 / L[ft] SPM [m/s]
A_STEEL_RP11L = 4 * 245000.0 * FT / 60.0


def natural_spm(depth_m: float, wave_speed_m_s: float = A_STEEL_RP11L) -> float:
    """Natural frequency of the (untapered) rod string ``N_0 = a / (4 L)`` in strokes/min.

    API RP 11L: ``N_0 = 245000 / L`` with ``L`` in ft (``a`` = 16 333 ft/s, steel
    rods with couplings).  The first longitudinal mode of a string hanging from the
    polished rod with a free bottom end has the period ``4 L / a``.

    Parameters
    ----------
    depth_m : float  String length [m].
    wave_speed_m_s : float  Sound speed [m/s].

    Returns
    -------
    float  [1/min]
    """
    return wave_speed_m_s / (4.0 * depth_m) * 60.0


def spm_for(rng, N0: float, stroke_in: float, accel_max: float = None) -> float:
    """Pumping speed of a population well [1/min].

    Design practice keeps the frequency ratio ``N / N_0`` low: near ``N / N_0 ~ 1/5 -
    1/3`` the 3rd-5th harmonics of the square fluid-load wave meet the first rod mode
    (the top-force transfer ``1 / cos(n (pi/2) N/N_0)`` grows without bound), and the
    surface card turns into the tilted, peaked "diamond" of a resonating string.  The
    ratio is drawn log-normal (:data:`NN0_MEDIAN` 0.06, within :data:`NN0_RANGE`
    0.02-0.30: long-stroke slow pumping, 2-8 SPM on most wells), then capped by
    :data:`SPM_RANGE` (12 SPM) and the peak-acceleration factor
    ``S N^2 / 70500 <= 0.12`` (S in in; above it light strings go into compression on the
    downstroke) and floored at 1.5 SPM.
    """
    r = float(np.exp(rng.normal(math.log(NN0_MEDIAN), NN0_SIGMA)))
    r = min(max(r, NN0_RANGE[0]), NN0_RANGE[1])
    accel_max = ACCEL_FACTOR_MAX if accel_max is None else accel_max
    N_max = min(SPM_RANGE[1], math.sqrt(accel_max * 70500.0 / stroke_in))
    return float(min(max(r * N0, SPM_RANGE[0]), N_max))


def _rod_tubing_friction_share(rng) -> float:
    """Rod-tubing Coulomb friction of a population well / rod weight in air [-].

    Vertical wells: 0-2 % (guides, couplings, paraffin).  Deviated and crooked wells
    (a share :data:`DEVIATED_SHARE`): the rods lean on the tubing wherever the hole bends,
    the side load times a steel-on-steel friction coefficient of 0.2-0.3 on a string whose
    inclination reaches 10-30 deg gives 3-12 % of the rod weight (the friction opens the
    card: upstroke loads raised, downstroke loads lowered, by the same amount).
    """
    if rng.random() < DEVIATED_SHARE:
        return float(rng.uniform(*DEVIATED_FRICTION_RANGE))
    return float(rng.uniform(0.0, 0.02))


def _weight_per_m(d: float) -> float:
    """Weight in air per length of an API rod (with couplings) or a solid steel sinker bar
    (1.25 in and larger) of diameter ``d`` [N/m]."""
    e = round(d / IN * 8)
    if e in ROD_WEIGHT_LB_FT:
        return ROD_WEIGHT_LB_FT[e] * LBF / FT
    return 7850.0 * math.pi * d ** 2 / 4.0 * G


def _rod_weight(tapers) -> float:
    """Weight in air of API steel tapers ``[(length_m, diameter_m), ...]`` [N]."""
    return sum(_weight_per_m(d) * Lk for Lk, d in tapers)


def rod_taper_fractions(rod_number: int, plunger_diameter_m: float, depth_m: float,
                        fluid_gradient_Pa_m: float = 0.433 * PSI / FT) -> list[tuple[float, float]]:
    """Taper lengths of an API rod string by the equal-top-stress rule (API RP 11L).

    Each taper's top carries everything below it; the fractions ``R_k`` are chosen so
    that the static top stress ``(F_o + sum w_j R_j L) / A_k`` is the same in every taper,
    with the fluid load ``F_o = A_pl * gradient * L``.  Solving the linear conditions
    gives ``sigma = (L + F_o/w_1) / (A_1/w_1 + sum_k (A_k - A_{k-1})/w_k)`` and
    ``R_1 = (sigma A_1 - F_o)/(w_1 L)``, ``R_k = sigma (A_k - A_{k-1})/(w_k L)``
    (``k = 1`` the smallest, bottom taper; ``w`` weight per length in air).

    Parameters
    ----------
    rod_number : int  API rod number, e.g. 86 [-].
    plunger_diameter_m : float  [m].
    depth_m : float  String length [m].
    fluid_gradient_Pa_m : float  Fluid gradient for the design load [Pa/m].

    Returns
    -------
    list of (length_m, diameter_m)
        Tapers from the top down.

    Raises
    ------
    ParameterError
        If the rod number is unknown or the bottom taper would have negative length
        (fluid load too large for these sizes).
    """
    hi, lo = divmod(int(rod_number), 10)
    if hi not in ROD_WEIGHT_LB_FT or lo not in ROD_WEIGHT_LB_FT or lo > hi:
        raise ParameterError(f"rod_number = {rod_number} is not an API rod number "
                             f"(known: {', '.join(map(str, ROD_NUMBERS))})")
    sizes = list(range(lo, hi + 1))  # bottom (smallest) first
    A = [math.pi * (s / 8.0 * IN) ** 2 / 4.0 for s in sizes]
    w = [ROD_WEIGHT_LB_FT[s] * LBF / FT for s in sizes]
    L = depth_m
    F_o = math.pi * plunger_diameter_m ** 2 / 4.0 * fluid_gradient_Pa_m * L
    if len(sizes) == 1:
        return [(L, sizes[0] / 8.0 * IN)]
    den = A[0] / w[0] + sum((A[k] - A[k - 1]) / w[k] for k in range(1, len(sizes)))
    sigma = (L + F_o / w[0]) / den
    R = [(sigma * A[0] - F_o) / (w[0] * L)]
    R += [sigma * (A[k] - A[k - 1]) / (w[k] * L) for k in range(1, len(sizes))]
    if R[0] <= 0.02:
        raise ParameterError(
            f"rod_number = {rod_number}: the fluid load {F_o:.0f} N is too large for the "
            f"bottom taper ({sizes[0]}/8 in) at {L:g} m")
    return [(r * L, s / 8.0 * IN) for r, s in zip(reversed(R), reversed(sizes), strict=True)]


def fibreglass_steel_string(rng, depth_m: float, tubing_id_m: float, plunger_diameter_m: float):
    """A fibreglass-steel combination string with sinker bars (top down) [m, m, kg/m^3, Pa].

    Fibreglass rods (E 48-55 GPa, density with the steel end fittings 2000-2500 kg/m^3,
    API 11C) make the upper 55-85 % of the string; steel rods (7/8 or 3/4 in) and 1.25 or
    1.5 in steel sinker bars (5-15 % of the length) below keep the fibreglass in tension
    on the downstroke.  Sizes follow the tubing bore (1.25 in fibreglass in 3-1/2 in tubing
    and larger, 1 in in 2-7/8 in, 7/8 in in 2-3/8 in).

    Returns
    -------
    (tuple of RodTaper, str)
        The tapers and a short description.
    """
    t_in = tubing_id_m / IN
    fg_in = 1.25 if t_in > 2.9 else (1.0 if t_in > 2.2 else 0.875)
    st_in = 0.875 if t_in > 2.2 else 0.75
    sb_in = 1.5 if t_in > 2.9 else 1.25
    # bars pass the pump's bore: the largest standard size below it (1 in on a 1.06 in pump)
    sb_in = max(b for b in (1.0, 1.25, 1.5) if b <= sb_in and (b < plunger_diameter_m / IN
                                                           or b == 1.0))
    f_sb = float(rng.uniform(0.05, 0.15))
    f_st = float(rng.uniform(0.10, 0.30))
    E_fg = float(rng.uniform(48e9, 55e9))
    rho_fg = float(rng.uniform(2000.0, 2500.0))
    L_sb, L_st = f_sb * depth_m, f_st * depth_m
    L_fg = depth_m - L_sb - L_st
    st = round(st_in * 8)
    rho_st = ROD_WEIGHT_LB_FT[st] * LBF / FT / (math.pi * (st_in * IN) ** 2 / 4 * G)
    tapers = (RodTaper(L_fg, fg_in * IN, rho_fg, E_fg),
              RodTaper(L_st, st_in * IN, rho_st, 30.5e6 * PSI),
              RodTaper(L_sb, sb_in * IN, 7850.0, 30.5e6 * PSI))
    text = (f"fibreglass {fg_in:g} in ({E_fg / 1e9:.0f} GPa) + steel {st_in:g} in + "
            f"{sb_in:g} in sinker bars")
    return tapers, text


def first_mode_spm(tapers, fluid_density_kgm3: float, plunger_mass_kg: float = 15.0) -> float:
    """First longitudinal natural frequency of a string, top fixed, bottom free [1/min].

    The lumped string of Eq. (1.2) (one element per ~25 m); for a uniform steel string it
    is ``a / (4 L)`` (:func:`natural_spm`).
    """
    from rodpump.simulator.rod_string import discretize, natural_frequencies

    L = sum(t.length_m for t in tapers)
    n = int(min(120, max(len(tapers) * 4, L / 25.0)))
    ra = discretize(RodStringParams(tapers=tuple(tapers), n_elements=n,
                                    plunger_mass_kg=plunger_mass_kg), fluid_density_kgm3)
    return float(natural_frequencies(ra, 1)[0]) / (2 * math.pi) * 60.0


def rod_string_stress(tapers, plunger_diameter_m, depth_m, fluid_gradient_Pa_m, accel_factor):
    """Peak top-rod stress estimate ``(W_rods (1 + alpha) + F_o) / A_top`` [Pa]."""
    W = _rod_weight(tapers)
    F_o = math.pi * plunger_diameter_m ** 2 / 4.0 * fluid_gradient_Pa_m * depth_m
    A_top = math.pi * tapers[0][1] ** 2 / 4.0
    return (W * (1.0 + accel_factor) + F_o) / A_top


def rod_string_min_stress(tapers, depth_m, fluid_density_kgm3, accel_factor, friction_share=0.0):
    """Minimum top-rod stress estimate ``W_rods ((1 - rho/rho_s)(1 - alpha) - f) / A_top`` [Pa].

    The buoyant rod weight less the downstroke acceleration and the rod-tubing friction
    (``f`` a share of the weight in air); with :func:`rod_string_stress` the stress range
    of the modified Goodman diagram (:func:`goodman_allowable_stress`).
    """
    W = _rod_weight(tapers)
    A_top = math.pi * tapers[0][1] ** 2 / 4.0
    return W * ((1.0 - fluid_density_kgm3 / 7850.0) * (1.0 - accel_factor)
                - friction_share) / A_top


def goodman_allowable_stress(min_stress_Pa: float, service_factor: float = 1.0,
                             tensile_Pa: float = ROD_TENSILE_PA) -> float:
    """Modified Goodman allowable peak rod stress of API RP 11BR [Pa].

    ``S_A = (T / 4 + 0.5625 S_min) SF`` with ``T`` the minimum tensile strength (grade D:
    115 000 psi) and ``SF`` the service factor (1.0 non-corrosive, 0.9 salt water for
    grade D, 0.65 for grade C in salt water, 0.5 with H2S).
    """
    return (tensile_Pa / 4.0 + 0.5625 * min_stress_Pa) * service_factor


def rod_service_factor(water_cut: float, rng) -> float:
    """API RP 11BR service factor of a population well's rods [-].

    Produced water is brine: wells with a water cut above 0.5 take the salt-water factors
    (0.65-0.9, by rod grade and inhibition), the others 0.9-1.0.
    """
    return float(rng.uniform(0.65, 0.9) if water_cut > 0.5 else rng.uniform(0.9, 1.0))


def scaled_motor(rated_kW: float, pole_pairs: int, line_V: float, f_Hz: float) -> MotorParams:
    """The dissertation's 30 kW motor scaled in per unit (impedance base ``U^2/P``).

    Resistances rise slightly for smaller motors (``(P/30 kW)^-0.15`` per unit), inductances
    follow the reactance base at the new frequency, the rotor inertia scales with
    ``(P/30 kW)^1.1 (z_p/2)`` and friction with the power.
    """
    s = seed_motor_params()
    P = rated_kW * 1e3
    zb = (line_V ** 2 / P) / (380.0 ** 2 / 30000.0)
    rfac = (P / 30000.0) ** -0.15
    lfac = zb * 50.0 / f_Hz
    w_sync = 2 * math.pi * f_Hz / pole_pairs
    return MotorParams(
        R_s_ohm=s.R_s_ohm * zb * rfac, R_r_ohm=s.R_r_ohm * zb * rfac,
        L_s_H=s.L_s_H * lfac, L_r_H=s.L_r_H * lfac, L_m_H=s.L_m_H * lfac,
        pole_pairs=pole_pairs, J_rotor_kgm2=0.35 * (P / 30000.0) ** 1.1 * pole_pairs / 2.0,
        B_friction_Nms=0.0066 * P / w_sync ** 2, R_fe_ohm=s.R_fe_ohm * zb,
        rated_voltage_line_V=line_V, rated_frequency_Hz=f_Hz, rated_power_W=P)


def api_unit_geometry(stroke_in: float, a_over_c: float = 155.00 / 111.06,
                      p_over_c: float = 132.01 / 111.06) -> UnitGeometry:
    """Conventional unit geometry with the given stroke, scaled from a C-320D-256-120 sheet.

    A and P are set from the proportions, K and I follow the sheet scaled by C; the crank
    radius R is corrected until the four-bar model gives ``stroke_in`` [in].
    """
    lam = stroke_in / _API_REF_STROKE_IN
    C = _API_REF["C"] * lam
    dims = dict(A=a_over_c * C, C=C, I=_API_REF["I"] * lam, K=_API_REF["K"] * lam,
                P=p_over_c * C, R=_API_REF["R"] * lam * (155.0 / 111.06) / a_over_c)
    for _ in range(4):
        g = UnitGeometry.from_api(**dims, unit="in")
        ratio = stroke_in * IN / g.stroke_m
        if abs(ratio - 1.0) < 1e-4:
            break
        dims["R"] *= ratio
    return g


#: Lufkin Mark II M-912D-365-168 API 11E dimensions [in] (tests/test_pumping_unit_types.py)
_MARK_II_REF = dict(A=334.0, C=270.0, I=202.56, K=math.hypot(202.56, 295.13 - 112.13),
                    P=193.5, R=63.56)
_MARK_II_REF_STROKE_IN = 168.0
#: share of steel strings with sinker bars at the bottom, and the bars' share of the length
SINKER_BAR_SHARE, SINKER_BAR_FRACTION = 0.4, (0.03, 0.12)
#: share of Mark II (class III, phased cranks) units in the population
MARK_II_SHARE = 0.2
#: Mark II units only on wells at least this deep [m], at a lower acceleration cap [-]
MARK_II_MIN_DEPTH_M = 900.0
#: long-stroke (144-192 in) units only on wells at least this deep [m]
LONG_STROKE_MIN_DEPTH_M = 600.0
#: Mark II counterweight phase: the cranks lag the crank pin by 180 - tau, tau = 19 deg
MARK_II_PHASE_RAD = -math.radians(161.0)


def mark_ii_geometry(stroke_in: float) -> UnitGeometry:
    """Mark II unit geometry with the given stroke, scaled from an M-912D-365-168 sheet.

    The dimensions scale with the stroke; the crank radius is corrected until the
    class III four-bar model gives ``stroke_in`` [in].  Turning counterclockwise with the
    well to the right (its only rotation), it has the slow upstroke (about 195 deg of
    crank angle) of the design.
    """
    lam = stroke_in / _MARK_II_REF_STROKE_IN
    dims = {k: v * lam for k, v in _MARK_II_REF.items()}
    for _ in range(4):
        g = UnitGeometry.from_api(**dims, unit="in", unit_type="mark_ii",
                                  rotation="counterclockwise")
        ratio = stroke_in * IN / g.stroke_m
        if abs(ratio - 1.0) < 1e-4:
            break
        dims["R"] *= ratio
    return g


#: the illustrative air-balanced (class III) unit of examples/air-balanced.toml [in]: A/C 2,
#: the crankshaft under the equalizer, the pitman about vertical (no catalogue dimension
#: sheet of an air-balanced unit was available); 144 in stroke
_AIR_REF = dict(A=210.0, C=105.0, I=105.0, K=183.1, P=150.0, R=35.25)
_AIR_REF_STROKE_IN = 144.0
#: its air cylinder: 14 in bore, pinned 1.8 m from the centre bearing, 0.8 m^3 of air at
#: the bottom of the stroke (scaled with the stroke: area and arm ~ lambda, volume ~ lambda^3)
_AIR_REF_CYL = dict(area_m2=0.0993, arm_m=1.8, volume_m3=0.8)
#: share of air-balanced long-stroke units among the wells at least AIR_BALANCED_MIN_DEPTH_M
#: deep, and their API 11E strokes [in] (air-balanced units are built for the long strokes)
AIR_BALANCED_SHARE, AIR_BALANCED_MIN_DEPTH_M = 0.12, 900.0
AIR_BALANCED_STROKES_IN = (144.0, 168.0, 192.0, 216.0, 240.0)


def air_balanced_geometry(stroke_in: float) -> UnitGeometry:
    """Air-balanced (class III) unit geometry with the given stroke [in].

    The illustrative 144 in unit of ``examples/air-balanced.toml`` scaled with the stroke;
    the crank radius is corrected until the class III four-bar model gives ``stroke_in``.
    """
    lam = stroke_in / _AIR_REF_STROKE_IN
    dims = {k: v * lam for k, v in _AIR_REF.items()}
    for _ in range(4):
        g = UnitGeometry.from_api(**dims, unit="in", unit_type="air_balanced",
                                  rotation="counterclockwise")
        ratio = stroke_in * IN / g.stroke_m
        if abs(ratio - 1.0) < 1e-4:
            break
        dims["R"] *= ratio
    return g


def air_balanced_masses(geom: UnitGeometry, stroke_in: float, F_up, F_dn, m_rod, w_cr,
                        imbalance: float = 1.0) -> UnitMasses:
    """Masses and air cylinder of a population air-balanced unit, pressure balanced.

    Beam, horsehead, pitman and equalizer masses of the example unit scaled with the
    stroke (``lambda^1.5``), no crank counterweights; the gauge air pressure at the bottom
    of the stroke equalises the quasi-static up- and downstroke torque peaks (the air
    moment is linear in that pressure, as the counterweight moment is in the mass:
    :func:`balance_counterweight` on the pressure), times ``imbalance``.
    """
    lam = stroke_in / _AIR_REF_STROKE_IN
    m0 = UnitMasses(counterweight_mass_kg=0.0, counterweight_radius_m=0.0,
                    beam_mass_kg=2500.0 * lam ** 1.5, horsehead_mass_kg=800.0 * lam ** 1.5,
                    pitman_mass_kg=400.0 * lam ** 1.5, equalizer_mass_kg=150.0 * lam ** 1.5,
                    crank_inertia_kgm2=900.0 * lam ** 3,
                    air_piston_area_m2=_AIR_REF_CYL["area_m2"] * lam,
                    air_arm_m=_AIR_REF_CYL["arm_m"] * lam,
                    air_volume_m3=_AIR_REF_CYL["volume_m3"] * lam ** 3,
                    air_pressure_Pa=0.0)
    p, _ = _balance_linear(geom, m0, "air_pressure_Pa", 1e6, F_up, F_dn, m_rod, w_cr,
                           hi=2e7)
    return dataclasses.replace(m0, air_pressure_Pa=p * imbalance)


def _balance_linear(geom, masses, field, step, F_up, F_dn, m_rod, w_cr, hi):
    """Value of ``masses.<field>`` (on which the net torque is linear) that minimises the
    quasi-static peak net torque, and that peak [unit of the field, Nm]."""
    from scipy.optimize import minimize_scalar

    T0 = _quasi_static_torque(geom, dataclasses.replace(masses, **{field: 0.0}),
                              F_up, F_dn, m_rod, w_cr)
    T1 = _quasi_static_torque(geom, dataclasses.replace(masses, **{field: step}),
                              F_up, F_dn, m_rod, w_cr)
    dT = (T1 - T0) / step

    def peak(m):
        return float(np.abs(T0 + m * dT).max())

    r = minimize_scalar(peak, bounds=(0.0, hi), method="bounded",
                        options={"xatol": step * 1e-3})
    return float(r.x), peak(float(r.x))


def peak_acceleration_ratio(geom: UnitGeometry, n: int = 360) -> float:
    """Peak polished-rod acceleration of a unit over the harmonic one, ``max|d2h/dphi2| / (S/2)``.

    ``d2h/dphi2`` is the derivative of the torque factor (the kinematics of Eq. (1.16));
    a crank turning at a constant ``omega`` gives the acceleration ``d2h/dphi2 omega^2``,
    the harmonic motion of the same stroke ``S/2 omega^2`` [-].
    """
    g = geom.to_nt()
    mnt = UnitMasses(counterweight_mass_kg=0.0, counterweight_radius_m=0.0).to_nt()
    d = [abs(unit_state(ph, g, mnt, 0.0)[2]) for ph in np.linspace(0.0, 2 * math.pi, n,
                                                                    endpoint=False)]
    return float(max(d) / (0.5 * geom.stroke_m))


def _quasi_static_torque(geom: UnitGeometry, masses: UnitMasses, F_up, F_dn, m_rod, w_cr,
                         n=180):
    """Net crank torque over a revolution for an idealised card [Nm] (array)."""
    g = geom.to_nt()
    mnt = masses.to_nt()
    phis = g.phi_bottom + np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    out = np.empty(n)
    for i, ph in enumerate(phis):
        h, TF, dTF, J_u, dJ_u, tau_grav = unit_state(ph, g, mnt, 0.0)
        up = TF > 0.0
        a = dTF * w_cr * w_cr
        F = (F_up if up else F_dn) + 0.5 * m_rod * a
        out[i] = F * TF - tau_grav
    return out


def balance_counterweight(geom: UnitGeometry, masses: UnitMasses, F_up, F_dn, m_rod, w_cr):
    """Counterweight mass [kg] that equalises the quasi-static up/downstroke torque peaks.

    The net crank torque is linear in the counterweight mass (the counterweight moment
    of Eq. (1.17) is ``m_cw g R_cw sin(...)``), so the torque curve is evaluated twice
    (at 0 and 1000 kg) and the minimax problem ``min_m max_phi |M_0(phi) + m dM(phi)|``
    is solved on the two arrays with a bounded scalar search.

    Returns
    -------
    (float, float)
        The counterweight mass [kg] and the peak net torque it leaves [Nm].
    """
    from scipy.optimize import minimize_scalar

    T0 = _quasi_static_torque(geom, dataclasses.replace(masses, counterweight_mass_kg=0.0),
                              F_up, F_dn, m_rod, w_cr)
    T1 = _quasi_static_torque(geom, dataclasses.replace(masses, counterweight_mass_kg=1000.0),
                              F_up, F_dn, m_rod, w_cr)
    dT = (T1 - T0) / 1000.0

    def peak(m):
        return float(np.abs(T0 + m * dT).max())

    hi = 2.0 * (F_up + F_dn) * geom.stroke_m / (2 * masses.counterweight_radius_m * G) + 1000
    r = minimize_scalar(peak, bounds=(0.0, hi), method="bounded", options={"xatol": 1.0})
    return float(r.x), peak(float(r.x))


def _oil_viscosity(api, T_C, wc, rng):
    """Liquid viscosity [Pa s]: Beggs-Robinson dead oil, emulsion factor below inversion."""
    T_F = T_C * 1.8 + 32.0
    x = 10 ** (3.0324 - 0.02023 * api) * T_F ** -1.163
    mu_o = (10 ** x - 1.0) * 1e-3
    mu_w = 0.5e-3
    if wc < 0.6:
        mu = mu_o * min((1.0 - wc) ** -2.5, 8.0)
    else:
        mu = mu_w * wc ** -2.5 * rng.uniform(1.0, 3.0)
    return float(min(max(mu, 3e-4), NORMAL_VISCOSITY_MAX))


def sample_well(seed: int, index: int, *, n_elements: int | None = None,
                liquid_rate_m3d: float | None = None) -> WellParams:
    """A random, realistic, simulable well, reproducible from ``(seed, index)``.

    Parameters
    ----------
    seed : int
        Population seed (one population per seed).
    index : int
        Well number within the population (>= 0).
    n_elements : int, optional
        Rod elements; default about one per 35 m (12-60).
    liquid_rate_m3d : float, optional
        The gross liquid rate the pump is sized for [m^3/d], in place of the drawn one
        (every other draw unchanged; the bore is still the smallest API bore that lifts it
        within the unit's load limit).  Default: drawn log-normal
        (``PRODUCTION_MEDIAN_M3D``).

    Returns
    -------
    WellParams
        Named ``pop-<seed>-<index>``; the normal working state (states are applied with
        :func:`rodpump.states.apply_states`).
    """
    for nm, v in (("seed", seed), ("index", index)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise ParameterError(f"{nm} = {v!r} must be a non-negative integer")
    if liquid_rate_m3d is not None:
        lo, hi = PRODUCTION_RANGE_M3D
        rng_s = f"the allowed range [{lo:g}, {hi:g}] m^3/d"
        try:  # a real number first (a string, list, complex or bool cannot be compared)
            q = as_number("liquid_rate_m3d", liquid_rate_m3d)
        except ParameterError:
            raise ParameterError(f"liquid_rate_m3d = {liquid_rate_m3d!r} is not a real number "
                                 f"in {rng_s}") from None
        if not lo <= q <= hi:
            raise ParameterError(f"liquid_rate_m3d = {liquid_rate_m3d!r} is outside {rng_s}")
    rng = np.random.default_rng([int(seed), int(index), 6])
    # the rod material is drawn from its own stream: a well drawn with steel rods is the
    # same well it was before fibreglass strings were added to the population
    rng_fg = np.random.default_rng([int(seed), int(index), 7])
    for _attempt in range(50):
        try:
            return _draw(rng, seed, index, n_elements, rng_fg, liquid_rate_m3d)
        except ParameterError:
            continue  # an inconsistent draw: redraw (reproducibly, from the same stream)
    raise ParameterError(f"sample_well(seed={seed}, index={index}): no consistent well in 50 draws")


def _draw(rng, seed, index, n_elements, rng_fg, liquid_rate_m3d=None) -> WellParams:
    # depth: most beam-pumped wells are 500-2500 m deep (log-normal, median 1200 m)
    D = float(np.clip(math.exp(rng.normal(math.log(DEPTH_MEDIAN_M), DEPTH_SIGMA)),
                      *DEPTH_RANGE_M))
    # fluid
    wc = float(min(rng.beta(1.2, 0.8), 0.98))
    api = float(rng.uniform(15.0, 45.0))
    rho_o = 141.5 / (131.5 + api) * 1000.0
    rho_w = float(rng.uniform(1000.0, 1100.0))
    rho = wc * rho_w + (1 - wc) * rho_o
    T_C = 20.0 + 0.03 * D * rng.uniform(0.7, 1.2)
    mu = _oil_viscosity(api, T_C, wc, rng)
    grad = rho * G
    # unit and speed.  A quarter of the wells are long-stroke slow units (144-192 in);
    # the others take a stroke drawn log-normal around 110 in (~2.8 m), longer on deeper
    # wells (the larger units that carry their loads).
    deep = (math.log(D) - math.log(DEPTH_RANGE_M[0])) / math.log(DEPTH_RANGE_M[1]
                                                                 / DEPTH_RANGE_M[0])
    if rng.random() < LONG_STROKE_SHARE and D >= LONG_STROKE_MIN_DEPTH_M:
        stroke_in = float(rng.choice([s for s in STROKES_IN if s >= 144]))
    else:
        mu_s = math.log(STROKE_MEDIAN_IN) + DEPTH_STROKE_SHIFT * (deep - 0.5)
        w = np.array([math.exp(-0.5 * ((math.log(s) - mu_s) / STROKE_SIGMA) ** 2)
                      for s in STROKES_IN])
        stroke_in = float(rng.choice(STROKES_IN, p=w / w.sum()))
    a_over_c = float(rng.uniform(*A_OVER_C_RANGE))
    # (a short front arm needs a longer pitman for the linkage to close over the crank
    # circle: P/C at least 1.05 + 0.5 (1.3 - A/C), e.g. 1.30 at the CYJ-like A/C 0.8)
    p_over_c = float(rng.uniform(max(P_OVER_C_RANGE[0], 1.05 + 0.5 * (1.3 - a_over_c)),
                                 P_OVER_C_RANGE[1]))
    # Mark II units (their phased cranks lower the peak torque of heavy deep wells) on wells
    # deeper than MARK_II_MIN_DEPTH_M; their fast downstroke has the larger acceleration,
    # hence the lower acceleration cap
    mark_ii = rng_fg.random() < MARK_II_SHARE and D >= MARK_II_MIN_DEPTH_M
    # air-balanced long-stroke units (their own stream: the other wells stay the same)
    rng_air = np.random.default_rng([int(seed), int(index), 9])
    air = (not mark_ii and rng_air.random() < AIR_BALANCED_SHARE
           and D >= AIR_BALANCED_MIN_DEPTH_M)
    if air:
        stroke_in = float(rng_air.choice(AIR_BALANCED_STROKES_IN))
        geom = air_balanced_geometry(stroke_in)
    elif mark_ii:
        geom = mark_ii_geometry(stroke_in)
    else:
        geom = api_unit_geometry(stroke_in, a_over_c, p_over_c)
    S = geom.stroke_m
    N0 = natural_spm(D)
    a_cap = PEAK_ACCEL_MAX_G / peak_acceleration_ratio(geom)
    N = spm_for(rng, N0, stroke_in, a_cap)
    alpha = stroke_in * N ** 2 / 70500.0
    # pump: the bore follows the well's gross liquid rate (log-normal, PRODUCTION_MEDIAN_M3D),
    # the smallest API bore that lifts it at this stroke and speed with a design volumetric
    # efficiency of 0.8 (slow long-stroke units take small plungers), limited by the
    # full-column fluid load F_max the unit and rods are sized for
    q_d = float(np.clip(math.exp(rng.normal(math.log(PRODUCTION_MEDIAN_M3D), PRODUCTION_SIGMA)),
                        *PRODUCTION_RANGE_M3D))
    if liquid_rate_m3d is not None:
        q_d = float(liquid_rate_m3d)  # (drawn above all the same: the later draws stay)
    F_max = float(rng.uniform(20e3, 80e3))
    bores = [b for b in PUMP_BORES_IN if math.pi * (b * IN) ** 2 / 4 * grad * D <= F_max]
    if not bores:
        bores = [PUMP_BORES_IN[0]]
    disp = [math.pi * (b * IN) ** 2 / 4 * stroke_in * IN * N * 1440.0 * 0.8 for b in bores]
    bore = float(next((b for b, q in zip(bores, disp, strict=True) if q >= q_d), bores[-1]))
    D_pl = bore * IN
    A_pl = math.pi * D_pl ** 2 / 4
    # tubing for the pump
    if bore <= 1.75:
        tub = "2-3/8" if rng.random() < 0.4 else "2-7/8"
    elif bore <= 2.25:
        tub = "2-7/8"
    elif bore <= 2.75:
        tub = "3-1/2"
    else:
        tub = "4-1/2"
    t_od, t_id, c_id = (v * IN for v in TUBING[tub])
    # rods: API strings designed for the full fluid column (the well pumped off), by the
    # modified Goodman diagram of API RP 11BR with the well's service factor (brine:
    # 0.65-0.9); the string drawn is the lightest whose Goodman loading is at or below a
    # target loading drawn in ROD_LOADING_RANGE (or the least loaded allowable one)
    fric = _rod_tubing_friction_share(rng)
    sf = rod_service_factor(wc, rng)
    target = float(rng.uniform(*ROD_LOADING_RANGE))
    # (grade D first; the deep wells no grade D string can carry take high-strength rods)
    for grade, tensile in ROD_GRADES:  # noqa: B007 (the grade found is used below)
        options = []
        for rn in POPULATION_ROD_NUMBERS:
            # (couplings fit the tubing; every taper passes the pump's bore, as the
            # well model requires)
            if rn // 10 * IN / 8 * 1.5 >= t_id or rn // 10 * IN / 8 >= D_pl:
                continue
            try:
                tp = rod_taper_fractions(rn, D_pl, D, grad)
            except ParameterError:
                continue
            s_max = rod_string_stress(tp, D_pl, D, grad, alpha)
            s_min = rod_string_min_stress(tp, D, rho, alpha, fric)
            loading = s_max / goodman_allowable_stress(max(s_min, 0.0), sf, tensile)
            if loading <= 1.0:
                options.append((loading, rn, tp))
        if options:
            break
    options.sort(key=lambda o: _rod_weight(o[2]))
    # the polished rod must not go into compression: the rods' buoyant weight, less the
    # downstroke acceleration and the rod-tubing friction, kept above 30 % of the fluid
    # load (the margin for the rod vibration the load release excites on a lightly damped
    # string; 1/2 in rods on a 2.5 in pump at 536 m went to -0.8 kN without it)
    F_o_design = math.pi * D_pl ** 2 / 4 * grad * D
    options = [(ld, rn, tp) for ld, rn, tp in options
               if _rod_weight(tp) * (1 - rho / 7850.0) * (1 - alpha) - fric * _rod_weight(tp)
               > MIN_LOAD_MARGIN * F_o_design]
    if not options:
        raise ParameterError("no rod string")
    below = [o for o in options if o[0] <= target]
    _, rn, tp = below[0] if below else min(options, key=lambda o: o[0])
    rod_text = f"API {rn} rods" + ("" if grade == "D" else f" (grade {grade})")
    # sinker bars (their own stream): in a share of the steel strings the bottom 3-12 % of
    # the length is 1.25 or 1.5 in solid steel bars (they keep the rods above in tension on
    # the downstroke; they pass the bore with clearance, so pumps of 1.5 in and up), kept
    # only if the string stays under its Goodman allowable
    rng_sb = np.random.default_rng([int(seed), int(index), 10])
    if rng_sb.random() < SINKER_BAR_SHARE and bore >= 1.5:
        sb_in = 1.5 if bore >= 1.75 and t_id / IN > 2.3 else 1.25
        L_sb = min(float(rng_sb.uniform(*SINKER_BAR_FRACTION)) * D, 0.8 * tp[-1][0])
        tp_sb = [*tp[:-1], (tp[-1][0] - L_sb, tp[-1][1]), (L_sb, sb_in * IN)]
        s_max = rod_string_stress(tp_sb, D_pl, D, grad, alpha)
        s_min = rod_string_min_stress(tp_sb, D, rho, alpha, fric)
        if s_max <= goodman_allowable_stress(max(s_min, 0.0), sf, tensile):
            tp = tp_sb
            rod_text += f" + {sb_in:g} in sinker bars"
    tapers = tuple(RodTaper(Lk, d, _weight_per_m(d) / (math.pi * d ** 2 / 4 * G), 30.5e6 * PSI)
                   for Lk, d in tp)
    pr_diam = (1.25 if tp[0][1] <= 0.75 * IN else 1.5) * IN
    # (fibreglass strings hang on pumps of 1.5 in and larger: their sinker bars, 1.25 in and
    # up, must pass the bore with clearance)
    use_fg = (rng_fg.random() < FIBREGLASS_SHARE and D >= FIBREGLASS_MIN_DEPTH_M
              and bore >= 1.5)
    if use_fg:
        tapers, rod_text = fibreglass_steel_string(rng_fg, D, t_id, D_pl)
        pr_diam = 1.5 * IN
        # the string's own first mode sets the speed (the heavy steel bottom on the soft
        # fibreglass lowers it); fibreglass strings are run closer to it than steel ones,
        # for the plunger overtravel that makes up for their stretch
        r = float(rng_fg.uniform(*FIBREGLASS_NN0_RANGE))
        N0 = first_mode_spm(tapers, rho)
        N = float(min(max(r * N0, SPM_RANGE[0]), math.sqrt(a_cap * 70500.0 / stroke_in),
                        SPM_RANGE[1]))
    n_el = n_elements if n_elements is not None else int(min(60, max(12, round(D / 35.0))))
    n_el = max(n_el, len(tapers))
    # Gibbs damping: the literature range for the mechanical and coupling losses plus the
    # Couette drag of this liquid on the rods
    # (log-uniform: a scale factor spread over an order of magnitude; lightly damped
    # strings, whose cards ring after the load changes, are as common as heavily damped)
    # The losses are spread along the string (rod-tubing contact, couplings, fluid drag):
    # the damping coefficient per unit rod mass c = pi a D / (2 L) [1/s] is the well
    # property, so the dimensionless factor is drawn at DAMPING_REF_DEPTH_M and grows with
    # the string length (a constant D put a viscous force of c m v ~ 0.15-0.7 x the rod
    # weight on the short strings of shallow long-stroke wells and under-damped the deep ones)
    D_ref = float(math.exp(rng.uniform(math.log(DAMPING_RANGE[0]), math.log(DAMPING_RANGE[1]))))
    D_damp = float(np.clip(D_ref * D / DAMPING_REF_DEPTH_M, *DAMPING_CLIP)) + couette_damping_factor(
        RodStringParams(tapers=tapers, n_elements=max(len(tapers), 2)), t_id, mu)
    # dry friction at the two ends of the string, a well property (its own stream)
    rng_fr = np.random.default_rng([int(seed), int(index), 11])
    F_pf, F_sb = (float(math.exp(rng_fr.uniform(math.log(lo), math.log(hi)))) * LBF
                  for lo, hi in (PLUNGER_FRICTION_RANGE_LBF, STUFFING_BOX_FRICTION_RANGE_LBF))
    rods = RodStringParams(
        tapers=tapers, n_elements=n_el, damping_factor=D_damp,
        plunger_friction_N=F_pf, stuffing_box_friction_N=F_sb,
        structural_damping_s=float(rng.uniform(5e-5, 3e-4)),
        coulomb_friction_N=fric * sum(
            t.density_kgm3 * t.area_m2 * t.length_m for t in tapers) * G,
        plunger_mass_kg=float(rng.uniform(8.0, 30.0)),
        polished_rod_diameter_m=pr_diam)
    # pump
    # gassy wells (a well property, drawn from its own stream): a little free gas past the
    # gas anchor, below what an analyst calls gas interference (the gas_interference state
    # starts at 0.05 and sets its own); the others let none through
    rng_gas = np.random.default_rng([int(seed), int(index), 8])
    gas = (float(rng_gas.uniform(*GASSY_FREE_GAS_RANGE)) if rng_gas.random() < GASSY_WELL_SHARE
           else 0.0)
    pump = PumpParams(
        free_gas_fraction=gas,
        plunger_diameter_m=D_pl, plunger_length_m=float(rng.choice([2, 3, 4, 5, 6])) * FT,
        plunger_clearance_m=float(rng.uniform(1, 4)) * 0.001 * IN / 2.0,
        # (fibreglass: spaced for the downstroke overtravel of the soft string)
        bottom_spacing_m=float(rng.uniform(0.2, 0.6)) + (0.3 * S if use_fg else 0.0),
        top_spacing_m=float(rng.uniform(0.5, 1.5)),
        cage_volume_m3=A_pl * float(rng.uniform(0.05, 0.2)),
        sv_seat_diameter_m=max(0.008, 0.50 * D_pl), tv_seat_diameter_m=max(0.007, 0.45 * D_pl))
    P_wh = float(rng.uniform(*WELLHEAD_PRESSURE_RANGE_PA))
    P_c = float(rng.uniform(0.1e6, min(1.5e6, 0.5 * grad * D)))
    wellbore = WellboreParams(pump_depth_m=D, tubing_outer_diameter_m=t_od,
                              tubing_inner_diameter_m=t_id, wellhead_pressure_Pa=P_wh)
    P_d = P_wh + grad * D
    # reservoir: equilibrium submergence h_t with the pump nearly full
    # (log-uniform: most wells are pumped down to a low submergence, a few stand high)
    # (log-uniform 30-1000 m, at most 0.7 of the depth: pumps are set well below the
    # dynamic level in many fields, 100-500 m of submergence, and pumped down in others)
    h_lo, h_hi = SUBMERGENCE_RANGE_M
    h_t = float(math.exp(rng.uniform(math.log(h_lo), math.log(
        max(1.5 * h_lo, min(h_hi, SUBMERGENCE_MAX_FRACTION * D))))))
    perf = float(rng.uniform(5.0, 50.0))
    P_wf = P_c + grad * (h_t + perf)
    W_rods = sum(t.density_kgm3 * t.area_m2 * t.length_m for t in tapers) * G
    W_rb = W_rods * (1.0 - rho / 8530.0)
    F_o = A_pl * (P_d - (P_c + grad * h_t))
    stretch = F_o * sum(t.length_m / (t.youngs_modulus_Pa * t.area_m2) for t in tapers)
    if stretch > (MAX_STRETCH_FRACTION_FG if use_fg else MAX_STRETCH_FRACTION) * S:
        # a design no engineer would run (the plunger stroke a fraction of the polished
        # rod's): redraw
        raise ParameterError("rod stretch over half the stroke")
    # plunger stroke: the strings overtravel, as a spring-mass string driven at
    # r = N / N_0 (S / (1 - r^2)), less the static stretch under the fluid load.  The inflow
    # at the design submergence is set at or above the displacement (factor 1.0-1.1): the
    # level then settles at or above h_t.  Below it (the former 0.85-0.95 of a
    # displacement estimate without overtravel) the pump outran the inflow and a third of
    # the "normal" wells were pumped off (submergence ~1 m, fillage 0.77-0.9).
    r_nn0 = N / N0
    S_p = max(S / (1.0 - r_nn0 * r_nn0) - stretch, 0.3 * S)
    # (fibreglass: the spring-mass estimate is up to ~15 % short of the distributed
    # string's overtravel, hence the larger margin)
    q_pump = A_pl * S_p * N / 60.0 * float(rng.uniform(1.0, 1.1)) * (1.2 if use_fg else 1.0)
    P_res = float(P_wf + rng.uniform(0.5e6, max(0.6e6, 0.6 * (P_d - P_wf))))
    P_res = min(P_res, 0.97 * (P_c + grad * (D + perf)) + 0.03 * P_wf)
    if P_res <= P_wf + 2e5:
        raise ParameterError("no drawdown")
    if rng.random() < 0.4:
        x = P_wf / P_res
        res = ReservoirParams(ipr="vogel", reservoir_pressure_Pa=P_res,
                              vogel_qmax_m3s=q_pump / (1 - 0.2 * x - 0.8 * x * x),
                              casing_pressure_Pa=P_c, casing_inner_diameter_m=c_id,
                              perforation_offset_m=perf)
    else:
        res = ReservoirParams(ipr="linear", reservoir_pressure_Pa=P_res,
                              productivity_index_m3sPa=q_pump / (P_res - P_wf),
                              casing_pressure_Pa=P_c, casing_inner_diameter_m=c_id,
                              perforation_offset_m=perf)
    # unit masses scaled from the C-456D-256-120 estimates, counterweight balanced
    lam = stroke_in / 120.0
    cw_r = float(geom.crank_radius_m * rng.uniform(1.25, 1.45))
    w_cr = 2 * math.pi * N / 60.0
    m_rod = W_rods / G
    F_up = W_rb + F_o + rods.coulomb_friction_N
    F_dn = W_rb - rods.coulomb_friction_N
    imbalance = float(np.clip(1.0 + rng.normal(0.0, 0.08), 0.8, 1.2))
    if air:
        masses = air_balanced_masses(geom, stroke_in, F_up, F_dn, m_rod, w_cr, imbalance)
    else:
        masses0 = UnitMasses(counterweight_mass_kg=0.0, counterweight_radius_m=cw_r,
                             counterweight_phase_rad=MARK_II_PHASE_RAD if mark_ii else 0.0,
                             beam_mass_kg=1200.0 * lam ** 1.5,
                             horsehead_mass_kg=700.0 * lam ** 1.5,
                             pitman_mass_kg=450.0 * lam ** 1.5,
                             equalizer_mass_kg=150.0 * lam ** 1.5,
                             crank_inertia_kgm2=900.0 * lam ** 3)
        m_cw, _ = balance_counterweight(geom, masses0, F_up, F_dn, m_rod, w_cr)
        masses = dataclasses.replace(masses0, counterweight_mass_kg=m_cw * imbalance)
    # the motor is sized for the worst case of the same unit: the well pumped off (intake at
    # casing pressure, the largest fluid load) with this counterweight
    F_o_max = A_pl * (P_d - P_c)
    T = _quasi_static_torque(geom, masses, W_rb + F_o_max + rods.coulomb_friction_N, F_dn,
                             m_rod, w_cr)
    T_pk, T_rms = float(np.abs(T).max()), float(np.sqrt(np.mean(T ** 2)))
    # supply, motor and transmission
    f = 60.0 if rng.random() < 0.35 else 50.0
    U = 460.0 if f == 60.0 else 380.0
    n_crank = N
    best = None
    for zp in (2, 3, 4, 5, 6):
        n_mot = 60.0 * f / zp * 0.975
        u_r = n_mot / n_crank
        for z in (24.0, 28.0, 30.0, 32.0, 36.0, 40.0):
            br = u_r / z
            if 2.0 <= br <= 8.0:
                cand = (abs(br - 4.5), zp, z, br)
                best = cand if best is None or cand < best else best
    if best is None:
        raise ParameterError("no drive ratio")
    _, zp, z, br = best
    eta = 0.97 * 0.96
    w_mot = 2 * math.pi * 60.0 * f / zp / 60.0 * 0.975
    u_r = w_mot / w_cr
    # thermal (RMS) and breakdown (peak) criteria with the margins usual for beam pumps
    # (the fluid load grows when a well pumps off, dynamic loads exceed the static estimate)
    # A parted string (rod_parting down to 5 % of the string left) leaves the counterweight
    # swinging against almost nothing: its quasi-static torque peak must stay under
    # PARTED_PEAK_PER_RATED x the rated torque (the scaled seed motor breaks down at
    # 1.8-1.96 x rated), or the training set records a stalled rod parting.
    T_part = _quasi_static_torque(geom, masses, 0.05 * W_rb, 0.05 * W_rb, 0.05 * m_rod, w_cr)
    T_need = max(1.8 * T_rms / (u_r * eta), T_pk / (u_r * eta) / 1.2,
                 float(np.abs(T_part).max()) / (u_r * eta) / PARTED_PEAK_PER_RATED)
    P_need = T_need * w_mot * float(rng.uniform(1.0, 1.4))
    kw = next((k for k in MOTOR_KW if k * 1e3 >= P_need), MOTOR_KW[-1])
    motor = scaled_motor(kw, zp, U, f)
    rated_point(motor)  # raises if inconsistent
    d1 = float(rng.uniform(0.12, 0.3)) * (kw / 30.0) ** 0.2
    trans = TransmissionParams(motor_sheave_diameter_m=d1, gearbox_sheave_diameter_m=d1 * br,
                               gear_ratio=z, belt_efficiency=0.97, gear_efficiency=0.96,
                               motor_sheave_inertia_kgm2=0.05 * (kw / 30.0),
                               gearbox_input_inertia_kgm2=2.0 * lam ** 2)
    fluid = FluidParams(density_kgm3=rho, viscosity_Pas=mu)
    name = f"pop-{seed}-{index}"
    desc = (f"population well: {D:.0f} m, {bore:g} in pump, {rod_text}, "
            f"{'Mark II ' if mark_ii else ('air-balanced ' if air else '')}"
            f"{stroke_in} in stroke, {N:.1f} SPM, "
            f"{kw:g} kW {zp * 2}-pole {U:g} V {f:g} Hz, "
            f"water cut {wc:.2f}, {api:.0f} API, {mu * 1e3:.1f} cP")
    return WellParams(name=name, description=desc, motor=motor,
                      supply=GridSupply(line_voltage_V=U, frequency_Hz=f), transmission=trans,
                      geometry=geom, masses=masses, rods=rods, pump=pump, fluid=fluid,
                      wellbore=wellbore, reservoir=res, simulation=SimulationSettings())
