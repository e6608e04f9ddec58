"""Speed variation within the stroke at the same cycle time (production), through the V/f
converter supply of the one kernel (``supply.kind = "vf"``; see
:mod:`rodpump.simulator.supply`): the sine of ``supply.speed_variation`` (slower upstroke,
faster downstroke) and, as data for the same kernel (``supply.speed_profile``), the shapes
of :func:`profile_shape` in both directions.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from rodpump.errors import ParameterError, check_range

__all__ = ["SHAPES", "SpeedProfileRow", "SpeedProfileStudy", "profile_shape",
           "speed_profile_study"]

#: in-stroke speed-profile shapes: name -> (what direction +1 does, what direction -1 does)
SHAPES = {
    "sine": ("slower upstroke, faster downstroke", "faster upstroke, slower downstroke"),
    "square": ("slower upstroke, faster downstroke (flat)",
               "faster upstroke, slower downstroke (flat)"),
    "bottom": ("slower at the bottom, faster at the top", "faster at the bottom, slower at the top"),
    "reversals": ("slower at both reversals, faster mid-stroke",
                  "faster at both reversals, slower mid-stroke"),
}


def _direction(direction) -> int:
    """``direction`` as the integer +1 or -1 (as ``--direction`` reads it), or a
    :class:`ParameterError`: a bool, a float or any other value is refused."""
    if isinstance(direction, (bool, np.bool_)) or not isinstance(direction, (int, np.integer)) \
            or direction not in (1, -1):
        raise ParameterError(f"direction = {direction!r} is not one of the allowed values "
                             "+1, -1 (an integer)")
    return int(direction)


def profile_shape(shape: str, k: float, direction: int = 1, *, up_fraction: float = 0.5,
                  n: int = 72) -> tuple:
    """Relative V/f frequency ``g`` over one crank revolution from the bottom of the stroke
    (``n`` values equally spaced in rotation) for ``supply.speed_profile``.

    The stroke phase ``psi`` runs linearly from 0 to pi over the upstroke (the first
    ``up_fraction`` of the revolution) and from pi to 2 pi over the downstroke; with
    ``s = direction`` (+1 or -1):

    * ``"sine"``: ``g = 1 - s k sin(psi)`` (with ``up_fraction = 0.5`` the shape of
      ``supply.speed_variation = k``);
    * ``"square"``: ``g = 1 - s k clip(2 sin(psi), -1, 1)`` (flat over each half stroke,
      30 deg ramps at the reversals);
    * ``"bottom"``: ``g = 1 - s k cos(psi)``;
    * ``"reversals"``: ``g = 1 - s k cos(2 psi)``.

    The converter scales ``g`` so that the cycle time is that of the constant frequency
    (:func:`rodpump.simulator.supply.speed_profile_mean`).

    Parameters
    ----------
    shape : one of :data:`SHAPES`
    k : float  relative variation, in [0, 0.5] [-]
    direction : the integer +1 or -1
    up_fraction : float  share of the crank revolution taken by the upstroke, in (0.3, 0.7)
    n : int  number of values, in [8, 100000]
    """
    if shape not in SHAPES:
        raise ParameterError(f"shape = {shape!r} must be one of {', '.join(SHAPES)}")
    direction = _direction(direction)
    k = check_range("speed_variation", k, 0.0, 0.5)
    u = check_range("up_fraction", up_fraction, 0.3, 0.7, lo_open=True, hi_open=True)
    n = int(check_range("n", n, 8, 100000))
    th = np.arange(n) / n
    psi = np.where(th < u, np.pi * th / u, np.pi + np.pi * (th - u) / (1.0 - u))
    w = {"sine": np.sin(psi), "square": np.clip(2.0 * np.sin(psi), -1.0, 1.0),
         "bottom": np.cos(psi), "reversals": np.cos(2.0 * psi)}[shape]
    return tuple(float(x) for x in 1.0 - direction * k * w)


@dataclass(frozen=True)
class SpeedProfileRow:
    """One simulated speed profile.

    Attributes
    ----------
    speed_variation : relative frequency variation k [-]
    energy_J : electrical energy per cycle (regeneration credited) [J]
    energy_no_credit_J : [J]
    volume_per_cycle_m3, volume_per_day_m3 : [m^3], [m^3/d]
    energy_per_m3_J : [J/m^3]; None when the run does not produce (``Summary.producing``)
    spm : [1/min]
    pprl_N, mprl_N : peak / minimum polished rod load [N]
    peak_gearbox_torque_Nm : [Nm]
    peak_motor_torque_Nm, rms_current_A : [Nm], [A]
    upstroke_time_s : [s]
    counterweight_radius_m : radius the run had (rebalanced: Gibbs' radius (3.7) of the
                             profile) [m]
    """

    speed_variation: float
    energy_J: float
    energy_no_credit_J: float
    volume_per_cycle_m3: float
    volume_per_day_m3: float
    energy_per_m3_J: float | None
    spm: float
    pprl_N: float
    mprl_N: float
    peak_gearbox_torque_Nm: float
    peak_motor_torque_Nm: float
    rms_current_A: float
    upstroke_time_s: float
    counterweight_radius_m: float = float("nan")


@dataclass
class SpeedProfileStudy:
    """Constant speed (``rows[0]``, k = 0) against speed profiles; ``best`` has the least
    energy per m^3 among the profiles whose production is within 2 % of constant speed.
    ``shape`` and ``direction`` name the profile (:func:`profile_shape`), ``rebalanced``
    whether each profile's counterweight was moved to its Gibbs radius."""

    rows: list
    best: SpeedProfileRow
    shape: str = "sine"
    direction: int = 1
    rebalanced: bool = False

    @property
    def description(self) -> str:
        """What the profile does, in words."""
        return SHAPES[self.shape][0 if self.direction > 0 else 1]

    @property
    def baseline(self) -> SpeedProfileRow:
        return self.rows[0]

    @property
    def saving_percent(self) -> float | None:
        """Energy per m^3 saved by ``best`` against constant speed [%]; ``None`` when the
        well does not produce at constant speed (no energy per volume)."""
        if self.baseline.energy_per_m3_J is None or self.best.energy_per_m3_J is None:
            return None
        return 100.0 * (1.0 - self.best.energy_per_m3_J / self.baseline.energy_per_m3_J)

    def to_dict(self) -> dict:
        from rodpump._results import to_plain

        return to_plain({"saving_percent": self.saving_percent, "best": self.best,
                         "baseline": self.baseline, "rows": self.rows, "shape": self.shape,
                         "direction": self.direction, "rebalanced": self.rebalanced})

    def to_dataframe(self):
        """One row per speed variation k (k = 0: constant speed)."""
        import pandas as pd

        from rodpump._results import to_plain

        return pd.DataFrame([to_plain(r) for r in self.rows])

    def __repr__(self) -> str:
        from rodpump._results import headline_repr

        return headline_repr(self, [("variations", [r.speed_variation for r in self.rows]),
                                    ("best_speed_variation", self.best.speed_variation),
                                    ("saving_percent", self.saving_percent)])


def _row(k, r, R=float("nan")) -> SpeedProfileRow:
    s = r.summary
    c = r.last_cycle
    t = c["t_s"]
    i_top = int(np.argmax(c["polished_rod_position_m"]))
    P = c["motor_active_power_W"]
    return SpeedProfileRow(
        speed_variation=float(k), energy_J=s.energy_per_cycle_J,
        energy_no_credit_J=float(np.trapezoid(np.maximum(P, 0), t)),
        volume_per_cycle_m3=s.volume_per_cycle_m3, volume_per_day_m3=s.volume_per_day_m3,
        energy_per_m3_J=s.energy_per_m3_J, spm=s.spm, pprl_N=s.pprl_N, mprl_N=s.mprl_N,
        peak_gearbox_torque_Nm=s.peak_gearbox_torque_Nm,
        peak_motor_torque_Nm=s.peak_motor_torque_Nm, rms_current_A=s.rms_stator_current_A,
        upstroke_time_s=float(t[i_top] - t[0]), counterweight_radius_m=float(R))


def speed_profile_study(p, variations=(0.1, 0.2, 0.3), *, shape: str = "sine",
                        direction: int = 1, rebalance: bool = False, n_elements=None,
                        progress=None) -> SpeedProfileStudy:
    """Simulate the well on a V/f converter at constant frequency and with each speed
    variation in ``variations`` (same mean frequency, i.e. the same SPM).

    ``shape`` / ``direction``: the profile (:func:`profile_shape`); the default, the sine
    with a slower upstroke, is ``supply.speed_variation``, any other is run as
    ``supply.speed_profile`` over the unit's own up- and downstroke.  ``rebalance``: each
    profile is run again with the counterweight at Gibbs' radius (3.7) of its own run, and
    that run is its row (constant speed stays as given).

    ``variations``: at least one relative variation k, each in (0, 0.5] [-] (k = 0, the
    constant-speed row, is always run first); ``direction``: the integer +1 or -1.  Other
    values raise :class:`ParameterError`, as ``energy speed-profile`` refuses them.
    """
    from rodpump.simulator.simulation import simulate

    if shape not in SHAPES:
        raise ParameterError(f"shape = {shape!r} must be one of {', '.join(SHAPES)}")
    direction = _direction(direction)
    if isinstance(variations, (str, bytes)) or not np.iterable(variations):
        raise ParameterError(f"variations = {variations!r} is not a list of speed variations "
                             "in the allowed range (0, 0.5]")
    # k = 0 is the constant-speed row every study has; a variation is in (0, 0.5] as on the
    # command line (``--variations``)
    ks = [0.0] + [float(check_range(f"variations[{i}]", k, 0.0, 0.5, lo_open=True))
                  for i, k in enumerate(variations)]
    if len(ks) < 2:
        raise ParameterError(f"variations = {variations!r} names no speed variation; give at "
                             "least one in the allowed range (0, 0.5]")
    g = p.geometry.to_nt()
    u = min(max(((g.phi_top - g.phi_bottom) % (2.0 * np.pi)) / (2.0 * np.pi), 0.31), 0.69)
    m_cw = p.masses.counterweight_mass_kg
    R0 = p.masses.counterweight_radius_m
    rows = []
    for k in ks:
        sp = replace(p.supply, kind="vf", speed_variation=0.0, speed_profile=None)
        if k > 0 and shape == "sine" and direction == 1:
            sp = replace(sp, speed_variation=k)
        elif k > 0:
            sp = replace(sp, speed_profile=profile_shape(shape, k, direction, up_fraction=u))
        q = replace(p, supply=sp)
        r = simulate(q, n_elements=n_elements)
        R = R0
        if rebalance and k > 0 and m_cw > 0:
            from rodpump.energy.counterbalance import balance_figures

            R1 = balance_figures(r).gibbs_max_moment_Nm / (9.80665 * m_cw)
            if np.isfinite(R1) and 0.2 * R0 < R1 < 3.0 * R0:
                R = float(R1)
                q = replace(q, masses=replace(q.masses, counterweight_radius_m=R))
                r = simulate(q, n_elements=n_elements)
        rows.append(_row(k, r, R))
        if progress:
            e = rows[-1].energy_per_m3_J
            progress(f"speed variation {k:.2f}: {rows[-1].energy_J / 1e3:.2f} kJ/cycle, "
                     + ("no production" if e is None else f"{e / 3.6e6:.3f} kWh/m3"))
    base = rows[0]
    meta = dict(shape=shape, direction=direction, rebalanced=bool(rebalance))
    if base.energy_per_m3_J is None:  # no production at constant speed: nothing to compare
        return SpeedProfileStudy(rows=rows, best=base, **meta)
    ok = [r for r in rows[1:] if r.energy_per_m3_J is not None
          and abs(r.volume_per_day_m3 / base.volume_per_day_m3 - 1) < 0.02]
    best = min(ok, key=lambda r: r.energy_per_m3_J) if ok else base
    if best.energy_per_m3_J > base.energy_per_m3_J:
        best = base
    return SpeedProfileStudy(rows=rows, best=best, **meta)
