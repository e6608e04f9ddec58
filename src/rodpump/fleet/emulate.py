"""A fleet emulator: wells drawn from the population, faults that develop over time, and the
stream of measured cards a real fleet would send, with the truth to score alarms against.

Each well (:func:`rodpump.states.population.sample_well`) gets a scenario: healthy, a
travelling-valve leak that worsens, a well that pumps off as its level falls, gas slugs, or
a rod that parts, with its onset time.  The well is simulated to periodic steady state in
the normal state and at a few severities of its fault; every card of the stream is the
simulated card of the severity reached at its time, measured through the well's own load
cell and position sensor (:func:`rodpump.states.measurement.measure_card`: fixed settings
per well, fresh noise per card).  Cards are written as text files with their metadata
lines (``Well``, ``Date``, ``SPM``), one folder per well, as pump-off controllers export
them; ``truth.json`` holds the scenarios and ``wells/<well>.toml`` the equipment.
"""

from __future__ import annotations

import datetime as dt
import json
from pathlib import Path

import numpy as np

from rodpump.errors import ParameterError, check_int, check_range

__all__ = ["SCENARIOS", "emulate_fleet", "score_alarms"]

#: scenario -> (state, how it develops)
SCENARIOS = {"healthy": (None, None), "tv_leak": ("travelling_valve_leak", "worsens"),
             "pump_off": ("fluid_pound", "worsens"), "gas_slugs": ("gas_interference", "slugs"),
             "rod_parting": ("rod_parting", "abrupt")}


def _card_text(well, t, spm, x, F) -> str:
    head = f"Well: {well}\nDate: {t:%Y-%m-%dT%H:%M:%S}\nSPM: {spm:.3f}\n"
    rows = "\n".join(f"{a:.4f},{b:.1f}" for a, b in zip(x, F, strict=True))
    return head + "position_m,load_N\n" + rows + "\n"


def emulate_fleet(out, *, wells: int = 20, days: float = 30.0, cards_per_day: int = 4,
                  seed: int = 0, fault_share: float = 0.5, start="2026-01-01T00:00:00",
                  progress: bool = False) -> dict:
    """Write the measurement stream of an emulated fleet to the folder ``out``.

    Parameters
    ----------
    out : path  output folder (created; an existing non-empty folder is refused)
    wells : int  number of wells, 1 ... 100000
    days : float  days of operation [d], (0, 3650]
    cards_per_day : int  cards each well sends a day, 1 ... 1440
    seed : int  population and scenario seed
    fault_share : float  share of wells that develop a fault, [0, 1]

    Returns
    -------
    dict  the truth: per well its scenario, state, onset time (ISO) and file count
    """
    from rodpump.config import params_to_toml
    from rodpump.errors import SimulationError
    from rodpump.io import WRITING_MARKER, atomic_write_text
    from rodpump.simulator.simulation import simulate
    from rodpump.states import apply_states, get_state
    from rodpump.states.measurement import CardSensor, measure_card
    from rodpump.states.population import sample_well

    n = check_int("wells", wells, 1, 100000)
    days = check_range("days", days, 0.0, 3650.0, lo_open=True, unit="d")
    cpd = check_int("cards_per_day", cards_per_day, 1, 1440)
    share = check_range("fault_share", fault_share, 0.0, 1.0)
    seed = check_int("seed", seed, 0, 2**32 - 1)
    try:
        t0 = dt.datetime.fromisoformat(str(start))
    except ValueError:
        raise ParameterError(f"start = {start!r} is not an ISO date-time") from None
    if not str(out).strip():
        raise ParameterError("--out = '': give the folder to write the stream to")
    out = Path(out)
    # empty, or the fresh folder of rodpump.io.output_folder (the CLI's output-folder policy)
    if out.exists() and (not out.is_dir() or any(q.name != WRITING_MARKER
                                                 for q in out.iterdir())):
        raise ParameterError(f"--out = {str(out)!r} is not an empty folder (the emulator writes "
                             "a new stream; give an empty or new folder)")
    try:
        (out / "wells").mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ParameterError(f"--out = {str(out)!r}: cannot create the folder "
                             f"({e.strerror or e})") from None
    rng = np.random.default_rng([int(seed), 77])
    faults = [k for k in SCENARIOS if k != "healthy"]
    truth = {"seed": int(seed), "days": days, "cards_per_day": cpd, "start": t0.isoformat(),
             "wells": {}}
    it = range(n)
    if progress:
        from tqdm import tqdm

        it = tqdm(it, unit="well", desc="emulate", leave=False)
    idx = 0
    for i in it:
        sc = faults[int(rng.integers(len(faults)))] if rng.random() < share else "healthy"
        onset_d = float(rng.uniform(0.25, 0.75) * days)
        while True:   # a well that does not simulate is replaced by the next one
            p = sample_well(int(seed), idx)
            idx += 1
            try:
                base = simulate(p)
                break
            except (ParameterError, SimulationError):
                continue
        name = f"W-{i + 1:04d}"
        state, how = SCENARIOS[sc]
        levels = {0.0: base}
        if state is not None:
            st = get_state(state)
            lo, hi = st.severity_min, st.severity_max
            sevs = [lo + f * (hi - lo) for f in ((0.3, 0.6, 0.9) if how == "worsens" else (0.6,))]
            for sv in sevs:
                try:
                    levels[sv] = simulate(apply_states(p, f"{state}:{sv:.6g}"))
                except (ParameterError, SimulationError):
                    continue
        sensor = CardSensor().resolved(np.random.default_rng([int(seed), i, 5]))
        wdir = out / name
        wdir.mkdir()
        atomic_write_text(out / "wells" / f"{name}.toml", params_to_toml(p.replace(name=name)))
        keys = sorted(levels)
        n_cards = max(1, int(round(days * cpd)))
        for k in range(n_cards):
            td = k / cpd + float(rng.uniform(0, 0.2)) / cpd
            if state is None or td < onset_d or len(keys) == 1:
                sev = 0.0
            elif how == "worsens":
                frac = min(1.0, (td - onset_d) / max(days - onset_d, 1e-9))
                sev = keys[1 + min(len(keys) - 2, int(frac * (len(keys) - 1)))]
            elif how == "slugs":
                sev = keys[-1] if rng.random() < 0.6 else 0.0
            else:
                sev = keys[-1]
            r = levels[sev]
            c = r.last_cycle
            m = measure_card(c["polished_rod_position_m"], c["polished_rod_load_N"],
                             c["t_s"] - c["t_s"][0], seed=int(seed) * 1_000_003 + i * 10007 + k,
                             sensor=sensor)
            t = t0 + dt.timedelta(days=td)
            (wdir / f"{name}_{t:%Y-%m-%dT%H-%M-%S}.csv").write_text(
                _card_text(name, t, r.summary.spm, m.position_m, m.load_N))
        truth["wells"][name] = {"scenario": sc, "state": state,
                                "onset": None if state is None else
                                (t0 + dt.timedelta(days=onset_d)).isoformat(),
                                "population_index": idx - 1, "cards": n_cards}
    atomic_write_text(out / "truth.json", json.dumps(truth, indent=1) + "\n")
    return truth


def score_alarms(store, truth: dict, *, max_delay_d: float = 1.0) -> dict:
    """Alarms of ``store`` against the emulator's ``truth``: detection delay per faulty well,
    share detected within ``max_delay_d`` days, false alarms per well-month (alarms on
    healthy wells, or before the onset; card-missing and chronic alarms are not counted)."""
    from sqlalchemy import select

    from rodpump.fleet.store import Alarm, Well

    max_delay_d = check_range("max_delay", max_delay_d, 0.0, 3650.0, unit="d")
    if not isinstance(truth, dict) or not isinstance(truth.get("wells"), dict) or \
            not truth.get("days"):
        raise ParameterError("truth: not an emulator truth.json (no 'wells' and 'days')")
    bad = next((n for n, tr in truth["wells"].items()
                if not isinstance(tr, dict) or "onset" not in tr), None)
    if bad is not None:
        raise ParameterError(f"truth: well {bad!r} has no 'onset' (not an emulator truth.json)")
    days = truth["days"]
    if isinstance(days, bool) or not isinstance(days, (int, float)) or not 0 < days < 1e6:
        raise ParameterError(f"truth: 'days' = {days!r} is not a number of days in (0, 1e+06)")
    for n, tr in truth["wells"].items():
        try:
            if tr["onset"] is not None:
                dt.datetime.fromisoformat(tr["onset"])
        except (TypeError, ValueError):
            raise ParameterError(f"truth: well {n!r} has the onset {tr['onset']!r}, not an ISO "
                                 "date-time or null") from None
    with store.session() as s:
        rows = s.execute(select(Well.name, Alarm.rule, Alarm.raised_at, Alarm.chronic)
                         .join(Alarm, Alarm.well_id == Well.id)).all()
        stored = set(s.scalars(select(Well.name)))
    if truth["wells"] and not stored & set(truth["wells"]):
        names = sorted(truth["wells"])
        raise ParameterError(
            f"truth: none of its {len(names)} wells ({', '.join(names[:3])}"
            f"{', ...' if len(names) > 3 else ''}) is in the store; ingest the emulated "
            f"stream into this store first")
    by: dict = {}
    for name, rule, at, chronic in rows:
        if rule != "card_missing" and not chronic:
            by.setdefault(name, []).append(at)
    delays, false = {}, 0
    for name, tr in truth["wells"].items():
        ats = sorted(by.get(name, []))
        if tr["onset"] is None:
            false += len(ats)
            continue
        on = dt.datetime.fromisoformat(tr["onset"])
        false += sum(1 for a in ats if a < on)
        after = [a for a in ats if a >= on]
        delays[name] = (after[0] - on).total_seconds() / 86400.0 if after else None
    faulty = len(delays)
    found = sum(1 for d in delays.values() if d is not None and d <= max_delay_d)
    well_months = len(truth["wells"]) * truth["days"] / 30.0
    return {"faulty_wells": faulty, "detected_within": found,
            "detected_share": found / faulty if faulty else None,
            "false_alarms": false, "false_alarms_per_well_month": false / well_months,
            "delays_d": delays}
