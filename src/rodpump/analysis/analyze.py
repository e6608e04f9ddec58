"""Field analysis of one surface card: :func:`analyze_card` -> :class:`AnalysisResult`.

Steps (what a diagnostic program does with a dynamometer card):

1. checks of the card itself: finite, enough points, a stroke and a load range; a card
   stored in reverse time order (negative enclosed area) is flipped and reported;
2. the downhole card by the damped wave equation (:mod:`rodpump.analysis.wave`, Gibbs
   or finite differences) with the damping factor of the parameter file, a given one,
   or the one that matches the card's energy;
3. the pump card in the simulator's convention (plunger position from its static
   bottom, fluid load ``A_pl (P_d - P)``), and the rod load at the pump as
   wave-equation programs print it (true axial force, negative on the downstroke by the
   pressure on the bottom rod and friction);
4. pump card figures (:mod:`rodpump.analysis.pumpcard`), rod stresses and Goodman
   loading per taper, buckling tendency (:mod:`rodpump.analysis.rods`), gearbox torque
   and counterbalance (:mod:`rodpump.analysis.torque`);
5. load-cell and position checks against the rod weight, the fluid load and the unit's
   stroke.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from rodpump.analysis.pumpcard import PumpCardFeatures, pump_card_features
from rodpump.analysis.rods import Buckling, buckling, taper_loading
from rodpump.analysis.torque import TorqueAnalysis, gearbox_torque
from rodpump.analysis.wave import StringModel, finite_difference, gibbs
from rodpump.errors import ParameterError, check_range

METHODS = ("gibbs", "fd")
#: fillage definitions (analysis.fillage_definition) and how every output names them
FILLAGE_DEFINITIONS = {
    "tv_open": "tv_open: downstroke plunger travel with the travelling valve open / gross "
               "plunger stroke (the simulator's definition)",
    "effective_max": "effective_max: effective / maximum plunger travel between the "
                     "load-transfer points (vendor / API style)",
}

#: Pull-rod (valve-rod) diameter by plunger size [in]: (largest plunger diameter, rod
#: diameter).  The common sizes of API Spec 11AX insert pumps' valve rods, as pump makers
#: list them (1 1/16 - 1 1/4 in bores 5/8 in, 1 1/2 - 1 3/4 in bores 3/4 in, 2 - 2 1/4 in
#: bores 7/8 in, larger (tubing pumps, whose plunger hangs from the rod string) 1 in).
#: Not transcribed from the standard's own table: give ``analysis.pull_rod_diameter_m``
#: from the pump's sheet when it is known.
PULL_ROD_DIAMETER_IN = ((1.30, 0.625), (1.90, 0.75), (2.30, 0.875), (99.0, 1.0))
_IN = 0.0254


def standard_pull_rod_diameter_m(plunger_diameter_m: float) -> float:
    """Default pull-rod diameter [m] for a plunger [m] (:data:`PULL_ROD_DIAMETER_IN`)."""
    d_in = float(plunger_diameter_m) / _IN
    for d_max, rod in PULL_ROD_DIAMETER_IN:
        if d_in <= d_max + 1e-9:
            return rod * _IN
    return PULL_ROD_DIAMETER_IN[-1][1] * _IN


def rod_load_convention(pull_rod_diameter_m: float, source: str) -> str:
    """One line naming the convention of the rod load at the pump (every card output)."""
    if pull_rod_diameter_m == 0.0:
        return ("rod load at the pump (buoyant convention, pull rod 0): effective force at "
                "the bottom of the rods, the true force plus the discharge pressure on the "
                "rod's cross-section; the fluid load on the plunger plus plunger friction, "
                "near zero on a full pump's downstroke")
    return (f"rod load at the pump (vendor convention): true axial force in the pull rod "
            f"({pull_rod_diameter_m / _IN:.4g} in, {source}) above the plunger, "
            f"T - P_d A_pull_rod; negative on the downstroke (compression by the discharge "
            f"pressure on the pull rod and plunger friction)")
#: harmonics kept by default (Gibbs); fewer when the card has fewer samples
DEFAULT_HARMONICS = 60


@dataclass(frozen=True)
class AnalysisOptions:
    """Inputs of an analysis that are not in the well's parameter file (``[analysis]``).

    Parameters
    ----------
    rod_grades : tuple of str, optional  API grade per taper (default D).
    tensile_strengths_Pa : tuple of float, optional  Tensile strength per taper [Pa].
    service_factor : float  API RP 11BR service factor [-].
    gearbox_rating_Nm : float, optional  Gear reducer rating [Nm].
    pull_rod_diameter_m : float, optional
        Pull rod (valve rod) between the rods and the plunger [m], for the rod load at the
        pump in the vendor convention; default :func:`standard_pull_rod_diameter_m`.
        ``0`` gives the buoyant convention (effective force, no pressure area), which
        some wave-equation vendors print (the shared field well's vendor card is within
        150 lbf of it, against 1,230 lbf with a 3/4 in pull rod).
    fillage_definition : str
        Which fillage is the headline ``fillage``: ``"tv_open"`` (the project's: plunger
        travel with the travelling valve open on the downstroke over the gross stroke) or
        ``"effective_max"`` (wave-equation vendors' / API style: effective over maximum
        plunger travel between the load-transfer points).  Both are always reported.
    """

    rod_grades: tuple | None = None
    tensile_strengths_Pa: tuple | None = None
    service_factor: float = 1.0
    gearbox_rating_Nm: float | None = None
    pull_rod_diameter_m: float | None = None
    fillage_definition: str = "tv_open"

    def __post_init__(self):
        check_range("analysis.service_factor", self.service_factor, 0.1, 1.0)
        if self.pull_rod_diameter_m is not None and self.pull_rod_diameter_m != 0.0:
            check_range("analysis.pull_rod_diameter_m", self.pull_rod_diameter_m, 0.005, 0.06,
                        unit="m")
        if self.fillage_definition not in FILLAGE_DEFINITIONS:
            raise ParameterError(f"analysis.fillage_definition = {self.fillage_definition!r} "
                                 f"must be one of {', '.join(FILLAGE_DEFINITIONS)}")
        if self.gearbox_rating_Nm is not None:
            check_range("analysis.gearbox_rating_Nm", self.gearbox_rating_Nm, 100.0, 1e7,
                        unit="Nm")


@dataclass(frozen=True)
class Check:
    """One load-cell / position / card check."""

    name: str
    ok: bool
    value: float
    expected: str
    message: str

    def to_dict(self):
        return asdict(self)


@dataclass
class AnalysisResult:
    """Result of :func:`analyze_card` (SI units; arrays over the card's samples)."""

    method: str
    spm: float
    period_s: float
    damping_factor: float
    damping_source: str           #: "params", "given", "energy match", "downstroke load zero"
    reversed_input: bool          #: the card was stored in reverse time order and flipped
    t_s: np.ndarray
    surface_position_m: np.ndarray  #: from the bottom of the stroke, time order
    surface_load_N: np.ndarray
    pump_position_m: np.ndarray     #: plunger position from its static bottom [m]
    pump_load_N: np.ndarray         #: fluid load on the plunger (simulator's convention) [N]
    pump_rod_load_N: np.ndarray     #: true axial force of the bottom rod (vendor convention) [N]
    pump_rod_load_shifted_N: np.ndarray  #: vendor card shifted so its downstroke level is 0 [N]
    features: PumpCardFeatures
    tapers: list = field(default_factory=list)      #: list of TaperLoading
    buckling: Buckling | None = None
    torque: TorqueAnalysis | None = None
    checks: list = field(default_factory=list)      #: list of Check
    surface_work_J: float = 0.0
    n_harmonics: int | None = None
    notes: list = field(default_factory=list)
    pull_rod_diameter_m: float = 0.0
    pump_rod_load_convention: str = ""
    fillage_definition: str = "tv_open"
    damping_failed: bool = False    #: --damping match found no solution (value kept)

    @property
    def fillage(self) -> float:
        """The headline fillage, by :attr:`fillage_definition` [-]."""
        f = self.features
        return f.fillage_effective_max if self.fillage_definition == "effective_max" \
            else f.fillage

    def cards(self):
        """The surface card and the computed pump card as a :class:`pandas.DataFrame`
        (``t_s``, ``surface_position_m``, ``surface_load_N``, ``pump_position_m``,
        ``pump_load_N``, ``pump_rod_load_N``)."""
        import pandas as pd

        return pd.DataFrame({k: np.asarray(getattr(self, k), dtype=float) for k in (
            "t_s", "surface_position_m", "surface_load_N", "pump_position_m", "pump_load_N",
            "pump_rod_load_N")})

    def to_dict(self) -> dict:
        """The figures of :meth:`summary` (plain data, NaN as None)."""
        from rodpump._results import to_plain

        return to_plain(self.summary())

    def __repr__(self) -> str:
        from rodpump._results import headline_repr

        f = self.features
        return headline_repr(self, [
            ("method", self.method), ("spm", self.spm),
            ("pprl_N", float(self.surface_load_N.max())),
            ("mprl_N", float(self.surface_load_N.min())),
            ("fillage", getattr(f, "fillage", None)),
            ("max_goodman_loading", max((t.goodman_loading for t in self.tapers
                                         if t.goodman_loading is not None), default=None)),
            ("damping_factor", self.damping_factor)])

    def summary(self) -> dict:
        """Every figure as a flat JSON-ready mapping (the CLI's summary.json)."""
        f = self.features.to_dict()
        d = {"method": self.method, "spm": self.spm, "period_s": self.period_s,
             "damping_factor": self.damping_factor, "damping_source": self.damping_source,
             "reversed_input_flipped": self.reversed_input, "n_points": int(len(self.t_s)),
             "n_harmonics": self.n_harmonics, "surface_work_J": self.surface_work_J,
             "pprl_N": float(self.surface_load_N.max()), "mprl_N": float(self.surface_load_N.min()),
             "surface_stroke_m": float(np.ptp(self.surface_position_m))}
        d.update(f)
        d["fillage_tv_open"] = f["fillage"]
        d["fillage"] = self.fillage
        d["fillage_definition"] = FILLAGE_DEFINITIONS[self.fillage_definition]
        d["damping_match_failed"] = self.damping_failed
        d["pull_rod_diameter_m"] = self.pull_rod_diameter_m
        d["pump_rod_load_convention"] = self.pump_rod_load_convention
        d["pump_rod_load_max_N"] = float(self.pump_rod_load_N.max())
        d["pump_rod_load_min_N"] = float(self.pump_rod_load_N.min())
        d["tapers"] = [t.to_dict() for t in self.tapers]
        d["max_goodman_loading"] = max((t.goodman_loading for t in self.tapers
                                        if t.goodman_loading is not None), default=None)
        d["buckling"] = self.buckling.to_dict() if self.buckling else None
        d["torque"] = self.torque.summary() if self.torque else None
        d["checks"] = [c.to_dict() for c in self.checks]
        d["checks_ok"] = all(c.ok for c in self.checks)
        d["notes"] = list(self.notes)
        return d


def _uniform(card_x, card_F, t, period):
    """Resample to equal time steps when the card has (uneven) times."""
    n = len(card_x)
    if t is None:
        return card_x, card_F
    tu = t[0] + np.arange(n) * period / n
    tt = np.concatenate((t, [t[0] + period]))
    return (np.interp(tu, tt, np.concatenate((card_x, [card_x[0]]))),
            np.interp(tu, tt, np.concatenate((card_F, [card_F[0]]))))


def _solve(method, x, T0, period, model, n_harmonics, depths, n_time):
    if method == "gibbs":
        return gibbs(x, T0, period, model, n_harmonics=n_harmonics, depths=depths)
    return finite_difference(x, T0, period, model, n_time=n_time)


def _stuffing_box_load(x, period_s, F_sb):
    """Packing friction on the polished rod as the dynamometer sees it [N]: ``+F_sb`` on the
    upstroke, ``-F_sb`` on the downstroke, smoothed over the simulator's
    ``V_EPS_STUFFING_BOX`` (:func:`rodpump.simulator.rod_string.stuffing_box_force`)."""
    if F_sb <= 0.0:
        return 0.0
    from rodpump.simulator.rod_string import V_EPS_STUFFING_BOX

    v = (_cyc_next(x) - _cyc_prev(x)) / (2.0 * period_s / len(x))
    return F_sb * v / np.sqrt(v * v + V_EPS_STUFFING_BOX ** 2)


def _cyc_next(a):
    """``np.roll(a, -1)`` for a 1-d array (a tenth of its overhead on card-sized arrays)."""
    return np.concatenate((a[1:], a[:1]))


def _cyc_prev(a):
    """``np.roll(a, 1)`` for a 1-d array."""
    return np.concatenate((a[-1:], a[:-1]))


def _pump_card(res, model, period):
    """Pump card (position from static bottom, plunger fluid load) from the string bottom."""
    u = res.u_bottom
    N = len(u)
    dt = period / N
    u_n, u_p = _cyc_next(u), _cyc_prev(u)
    v = (u_n - u_p) / (2 * dt)
    a = (u_n - 2 * u + u_p) / (dt * dt)
    # plunger as a lumped mass at the bottom (the simulator's bottom node)
    F_pl = (res.T_bottom - model.plunger_weight_N - model.plunger_mass_kg * (a + model.c * v)
            - model.plunger_drag_Ns_m * v
            - model.plunger_friction_N * v / np.sqrt(v * v + model.v_eps * model.v_eps))
    # relative to the barrel: an unanchored barrel rises as the tubing sheds the fluid load
    x_pl = u - model.static_reference_m() - model.c_tub * F_pl / model.A_pl
    return x_pl, F_pl


@functools.lru_cache(maxsize=16)
def _cached_string_model(params) -> StringModel:
    m = StringModel.from_params(params)
    for v in vars(m).values():          # shared between calls: read-only
        if isinstance(v, np.ndarray):
            v.setflags(write=False)
    return m


def _string_model(params) -> StringModel:
    """:meth:`StringModel.from_params` of the well, cached for repeated cards of one well
    (it builds the simulator's model, about 0.5 ms); parameters that cannot be hashed
    are not cached."""
    try:
        return _cached_string_model(params)
    except TypeError:
        return StringModel.from_params(params)


def _cycle_from_bottom(x, F, per, tt=None):
    """The checked card as the wave equation takes it: one whole cycle (refused when it
    does not close), at equal time steps, in time order (flipped when stored in reverse),
    starting at the bottom of the stroke, position from the bottom.  Returns ``(x [m],
    F [N], surface work [J], reversed, notes)``."""
    from rodpump.analysis.card import Card

    card = Card(x, F, period_s=per)  # validates the data
    notes = []
    x, F = card.position_m, card.load_N
    if not float(np.max(F)) > 0.0:
        # the rods hang from the polished rod: its load is a tension over most of the stroke
        raise ParameterError(
            f"surface card: peak load = {float(np.max(F)):g} N is outside the allowed range "
            f"(0, 2e6] N (a polished rod load is a tension; check the load column, its sign "
            f"and unit, or whether this is a pump card)")
    # one whole cycle: the record comes back near its start (the rule of diagnose, for the
    # same reason: half a stroke has no downstroke to analyse)
    k = max(2, x.size // 40)
    sx, sF = float(np.ptp(x)), float(np.ptp(F))
    if sx > 0 and sF > 0:
        gap = min(math.hypot((x[-1] - x[0]) / sx, (F[-1] - F[0]) / sF),
                  math.hypot((np.median(x[-k:]) - np.median(x[:k])) / sx,
                             (np.median(F[-k:]) - np.median(F[:k])) / sF))
        if gap > 0.25:
            raise ParameterError(
                f"card does not close: last and first samples are {100 * gap:.0f} % of the "
                f"stroke/load range apart (not one full cycle); give one whole stroke, "
                f"bottom to top and back")
    if tt is not None:
        x, F = _uniform(x, F, tt, per)
    reversed_input = False
    W = float(np.sum(0.5 * (F + _cyc_next(F)) * (_cyc_next(x) - x)))
    if W < 0:
        x, F = x[::-1].copy(), F[::-1].copy()
        reversed_input = True
        W = -W
        notes.append("the card was stored in reverse time order (negative enclosed area); "
                     "it was flipped")
    # start the cycle at the bottom of the stroke; position from the bottom
    i0 = int(np.argmin(x))
    x = np.concatenate((x[i0:], x[:i0])) - x[i0]     # np.roll without its overhead
    F = np.concatenate((F[i0:], F[:i0]))
    return x, F, W, reversed_input, notes


def analyze_card(position_m, load_N, params, method: str = "gibbs", *, period_s=None,
                 spm=None, t_s=None, damping=None, n_harmonics=None, n_time: int = 400,
                 options: AnalysisOptions | None = None, torque: bool = True,
                 fluid_level_m: float | None = None) -> AnalysisResult:
    """Analyse one surface card of a well.

    Parameters
    ----------
    position_m : array_like  Polished rod position, one cycle, equal time steps [m].
    load_N : array_like  Polished rod load [N].
    params : WellParams  The well (rods, fluid, pump, wellbore, unit).
    method : {"gibbs", "fd"}
    period_s, spm : float, optional
        Stroke period [s] or strokes per minute; one of them (or ``t_s``) is required.
    t_s : array_like, optional  Sample times [s] (the card is resampled to equal steps).
    damping : None, float or "match"
        Gibbs damping factor D: ``None`` takes ``params.rods.damping_factor`` (the
        simulator's definition, ``c = pi a D / (2 L)``), a number is used as given,
        ``"match"`` finds the D whose pump card work equals the hydraulic work (the
        energy balance of the literature, Everitt and Jennings 1992): with a measured
        ``fluid_level_m`` the lift pressure ``P_d - P_in`` times ``A_pl`` times the net
        stroke, else the card's own fluid load times the travel between the half-load
        points (poorly conditioned when the rods dissipate little: see notes).
        ``"downstroke"`` finds the D at which the pump card's downstroke load level
        (plunger friction out) is zero: with the travelling valve open the chamber is at
        the discharge pressure and the plunger carries no fluid load (Eq. (1.22) with
        ``P = P_d``), while the card's mean is fixed by the rod weight whatever D, so the
        lower level falls with too little damping and rises with too much.  Needs no
        fluid level; needs a travelling valve open over part of the downstroke (not a
        flowing well or a stuck valve) and a calibrated load cell (a load offset moves
        the lower level one for one: see docs/analysis.md).
    n_harmonics : int, optional  Gibbs harmonics (default 60 or Nyquist).
    n_time : int  Finite-difference time grid (minimum points) [-].
    fluid_level_m : float, optional
        Measured (acoustic) dynamic fluid level below surface [m], for ``damping="match"``.
    options : AnalysisOptions
    torque : bool  Also the gearbox torque analysis.

    Returns
    -------
    AnalysisResult
    """
    if method not in METHODS:
        raise ParameterError(f"--method = {method!r} must be one of {', '.join(METHODS)}")
    options = options or AnalysisOptions()
    x = np.asarray(position_m, dtype=float)
    F = np.asarray(load_N, dtype=float)
    tt = None if t_s is None else np.asarray(t_s, dtype=float)
    per = None
    if tt is not None:
        if tt.shape != x.shape or np.any(np.diff(tt) <= 0):
            raise ParameterError("t_s must increase strictly and match the card's length")
        per = float(tt[-1] - tt[0] + np.median(np.diff(tt)))
    if period_s is not None:
        per = float(period_s)
    elif spm is not None:
        check_range("spm", spm, 0.1, 120.0, unit="1/min")
        per = 60.0 / float(spm)
    if per is None:
        raise ParameterError("the stroke period is unknown: give spm (--spm), period_s or a "
                             "time column")
    x, F, W, reversed_input, notes = _cycle_from_bottom(x, F, per, tt)
    N = len(x)
    model = _string_model(params)
    nh_max = (N - 1) // 2
    nh = min(DEFAULT_HARMONICS, nh_max) if n_harmonics is None else int(
        check_range("n_harmonics", n_harmonics, 1, nh_max))
    # rod tension at the top: the measured load, plus the wellhead pressure on the polished
    # rod, less the stuffing-box packing friction between the dynamometer and the rods
    # (Coulomb, against the polished rod's velocity; smoothed as in the simulator)
    T0 = F + model.P_wh * model.A_pr - _stuffing_box_load(x, per, model.stuffing_box_friction_N)
    L = model.total_length
    depths = np.linspace(max(0.0, L - model.length[-1]), L, 11)

    def run(m):
        res = _solve(method, x, T0, per, m, nh, depths, n_time)
        xp, Fp = _pump_card(res, m, per)
        return res, xp, Fp

    src = "params"
    damping_failed = False
    if damping is None:
        pass
    elif isinstance(damping, str) and damping == "downstroke":
        model, msg = _downstroke_damping(run, model, params, per)
        src = "downstroke load zero"
        if msg:
            notes.append(msg)
            damping_failed = True
            src = f"downstroke match FAILED, kept {model.damping_factor:g} from the parameters"
    elif isinstance(damping, str):
        if damping != "match":
            raise ParameterError(f"--damping = {damping!r} must be a number in [0, 5], "
                                 "'match' or 'downstroke'")
        if fluid_level_m is not None:
            check_range("fluid_level_m", fluid_level_m, 0.0, params.wellbore.pump_depth_m,
                        unit="m")
        if fluid_level_m is None:
            notes.append("WARNING: damping matched to the card's own energy without a "
                         "measured fluid level: poorly conditioned, the pump card, fillage and "
                         "fluid load can be far off (a full pump read as half full); give "
                         "--fluid-level (acoustic) or a damping factor")
        model, msg = _match_damping(run, model, params, per, fluid_level_m)
        src = "energy match"
        if msg:
            notes.append(msg)
            damping_failed = True
            src = f"energy match FAILED, kept {model.damping_factor:g} from the parameters"
    else:
        model = model.with_damping(float(damping))
        src = "given"
    res, xp, Fp = run(model)
    if not (np.all(np.isfinite(xp)) and np.all(np.isfinite(Fp))):
        raise ParameterError("the wave equation gave a non-finite pump card: check the card "
                             "and the rod string (--params)")
    feats = _features(xp, Fp, params, 60.0 / per)
    # rod load at the pump as wave-equation programs print it: true force of the bottom rod
    if options.pull_rod_diameter_m is not None:
        d_pull, d_src = float(options.pull_rod_diameter_m), "given"
    else:
        d_pull = standard_pull_rod_diameter_m(params.pump.plunger_diameter_m)
        d_src = (f"standard for a {params.pump.plunger_diameter_m / _IN:.4g} in plunger; set "
                 f"analysis.pull_rod_diameter_m")
    rod_load = res.T_bottom - model.P_d * (0.25 * np.pi * d_pull * d_pull)
    up, dn = feats.load_upper_N, feats.load_lower_N
    rod_shift = Fp - dn  # vendor card shifted by buoyancy / bottom friction to a zero floor
    tapers = taper_loading(res.T_taper_tops, model, grades=options.rod_grades,
                           tensile_Pa=options.tensile_strengths_Pa,
                           service_factor=options.service_factor)
    if method == "gibbs" and res.T_depths.shape[0]:
        bk = buckling(depths, res.T_depths.min(axis=-1), L, float(res.T_bottom.min()))
    else:
        bk = buckling([L], [res.T_bottom.min()], L, float(res.T_bottom.min()))
    tq = None
    if torque:
        tq = gearbox_torque(x, F, per, params.geometry, params.masses,
                            rating_Nm=options.gearbox_rating_Nm)
    checks = _checks(x, F, feats, model, params, up, dn)
    return AnalysisResult(
        method=method, spm=60.0 / per, period_s=per, damping_factor=model.damping_factor,
        damping_source=src, reversed_input=reversed_input, t_s=np.arange(N) * per / N,
        surface_position_m=x, surface_load_N=F, pump_position_m=xp, pump_load_N=Fp,
        pump_rod_load_N=rod_load, pump_rod_load_shifted_N=rod_shift, features=feats,
        tapers=tapers, buckling=bk, torque=tq, checks=checks, surface_work_J=W,
        n_harmonics=nh if method == "gibbs" else None, notes=notes,
        pull_rod_diameter_m=d_pull, pump_rod_load_convention=rod_load_convention(d_pull, d_src),
        fillage_definition=options.fillage_definition, damping_failed=damping_failed)


def _features(xp, Fp, params, spm):
    return pump_card_features(
        xp, Fp, A_pl=params.pump.plunger_area_m2, P_d=params.discharge_pressure_Pa, spm=spm,
        pump_depth_m=params.wellbore.pump_depth_m, rho_f=params.fluid.density_kgm3,
        P_casing=params.reservoir.casing_pressure_Pa)


def _bisect(below, lo: float, hi: float, tol: float = 1e-4) -> float:
    """The damping factor D of a sign change in [lo, hi], halved at most 40 times until
    narrower than ``tol``; ``below(D)`` is true where the root lies above D."""
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if below(mid):
            lo = mid
        else:
            hi = mid
        if hi - lo < tol:
            break
    return 0.5 * (lo + hi)


def _match_damping(run, model, params, per, fluid_level_m=None):
    """Damping factor whose pump-card work equals the hydraulic work (bisection).

    With a measured fluid level the hydraulic work is ``(P_d - P_in) A_pl S_net``
    (``P_in = P_c + rho g (H - level)``), nearly independent of D, so the balance is well
    conditioned.  Without it the card's own fluid load times the plunger travel between
    the half-load points of up- and downstroke (the area of the parallelogram a pump card
    would be without rod losses) is the target; both sides then change with D and the
    answer is only indicative.
    """
    from rodpump.analysis.pumpcard import half_load_stroke

    spm = 60.0 / per
    if fluid_level_m is not None:
        P_in = (params.reservoir.casing_pressure_Pa + params.fluid.density_kgm3 * 9.80665
                * (params.wellbore.pump_depth_m - fluid_level_m))
        dP = params.discharge_pressure_Pa - P_in

        # the net stroke hardly depends on D: take it at the parameters' D, so that the
        # target is fixed and the pump work (falling with D) crosses it once
        _, xp0, Fp0 = run(model)
        W_h = dP * params.pump.plunger_area_m2 * _features(xp0, Fp0, params, spm).net_stroke_m

    def g(D):
        m = model.with_damping(D)
        _, xp, Fp = run(m)
        f = _features(xp, Fp, params, spm)
        if fluid_level_m is not None:
            return f.work_J - W_h
        return f.work_J - f.fluid_load_N * half_load_stroke(xp, Fp, f.load_upper_N, f.load_lower_N)

    lo, hi = 0.0, 2.0
    g_lo, g_hi = g(lo), g(hi)
    if not (g_lo > 0 > g_hi):
        return model, ("energy-matched damping has no solution in D = [0, 2] for this card "
                       f"(residual {g_lo:.3g} J at 0, {g_hi:.3g} J at 2); kept D = "
                       f"{model.damping_factor:g} from the parameters")
    return model.with_damping(_bisect(lambda D: g(D) > 0, lo, hi)), None


def _downstroke_damping(run, model, params, per):
    """Damping factor at which the pump card's lower load level is zero: the first
    crossing from below on steps of 0.05 in D = [0, 1], then bisection (the level rises
    with D, since the card's mean does not move; at large D the card collapses and its
    levels mean nothing, hence the first crossing)."""
    spm = 60.0 / per

    def g(D):
        _, xp, Fp = run(model.with_damping(D))
        return _features(xp, Fp, params, spm).load_lower_N

    lo, g_lo = 0.0, g(0.0)
    hi = None
    if g_lo < 0:
        for D in np.arange(1, 21) * 0.05:
            if g(D) >= 0:
                hi = float(D)
                break
            lo = float(D)
    if hi is None:
        return model, ("the pump card's downstroke load is not zero for any D in [0, 1] "
                       f"({g_lo:.3g} N at 0: a load-cell offset, a wrong rod string or no "
                       f"travelling-valve opening); kept D = {model.damping_factor:g} from "
                       f"the parameters")
    return model.with_damping(_bisect(lambda D: g(D) < 0, lo, hi)), None


def _checks(x, F, feats, model, params, up, dn) -> list[Check]:
    """Load-cell and position checks (as commercial diagnostic programs make them)."""
    out = []
    W_rf = model.buoyant_weight_N + model.plunger_weight_N - model.P_wh * model.A_pr
    out.append(Check(
        "rod_weight_within_card", bool(F.min() < W_rf < F.max()), W_rf,
        f"MPRL {F.min():.0f} N < buoyant rod weight < PPRL {F.max():.0f} N",
        "the buoyant rod weight lies inside the card's load range" if F.min() < W_rf < F.max()
        else "the buoyant rod weight is outside the card's load range: load cell offset or "
             "scale, wrong rod string, or a parted string"))
    F_max_fluid = model.A_pl * (model.P_d - params.reservoir.casing_pressure_Pa)
    off = dn  # expected downstroke fluid load on the plunger is ~0 (valve loss only)
    tol = 0.1 * max(F_max_fluid, 1.0)
    ok = abs(off) <= tol
    out.append(Check(
        "pump_card_downstroke_load", ok, off, f"|downstroke pump load| <= {tol:.0f} N "
        f"(10 % of the largest fluid load {F_max_fluid:.0f} N)",
        "downstroke load of the pump card is near zero" if ok else
        f"downstroke pump load {off:.0f} N: a load cell offset of about {off:.0f} N or a scale "
        f"error of about {100 * off / max(W_rf, 1.0):+.1f} % (rod weight {W_rf:.0f} N), "
        "or friction not in the model"))
    ok = up - dn <= 1.1 * F_max_fluid
    out.append(Check(
        "fluid_load_possible", bool(ok), up - dn, f"<= 1.1 x A_pl (P_d - P_casing) = "
        f"{1.1 * F_max_fluid:.0f} N",
        "fluid load within what the well can put on the plunger" if ok else
        "fluid load larger than the whole column can produce: load cell scale too high or "
        "wrong pump / depth in the parameters"))
    H = params.wellbore.pump_depth_m
    lvl = feats.fluid_level_depth_m
    ok = 0.0 <= lvl <= H
    out.append(Check(
        "fluid_level_inside_well", bool(ok), lvl, f"in [0, {H:g}] m (surface to pump)",
        "fluid level from the pump card lies between surface and pump" if ok else
        ("fluid level below the pump: the fluid load is larger than the annulus allows "
         "(load cell scale, gas in the annulus column, or wrong pump / fluid density)"
         if lvl > H else "fluid level above the surface: the fluid load is smaller than the "
         "column (a flowing well, leaking valves, or the load cell reads low)")))
    S_geo = params.geometry.stroke_m
    S = float(np.ptp(x))
    ok = abs(S / S_geo - 1.0) <= 0.05
    out.append(Check(
        "stroke_matches_unit", bool(ok), S, f"within 5 % of the unit's stroke {S_geo:.3f} m",
        "card stroke matches the unit geometry" if ok else
        "card stroke differs from the unit's stroke: position transducer scale or the crank "
        "hole in the parameters"))
    return out
