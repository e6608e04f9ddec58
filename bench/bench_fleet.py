"""Benchmark of fleet surveillance (prints figures and ratios; no assertions).

    .venv/bin/python bench/bench_fleet.py [--wells 20] [--cards 100] [--pg URL] [--readers N]

Writes W wells x C measured cards (seed-default and deep-tapered simulated once each, then
measured through a drawn load cell and position sensor per card: rodpump.states.measurement)
into a temporary folder, then times into a fresh store (SQLite; and PostgreSQL with --pg or
$RODPUMP_TEST_PG_URL): ingest, and analysis with the wave-equation pump card (the wells
registered with their equipment) and without it (diagnosis and loads).  Prints wall and
CPU seconds (cards per CPU-second: per core, what a shared machine's load does not
change), the projection to 100,000 cards on 2 cores (target < 10 min), the per-card
paths measured in the same process (the general text reader, analyze_card one card at a
time) and the machine_probe figure.
"""

from __future__ import annotations

import datetime as dt
import os
import sys
import tempfile
import time
from pathlib import Path

from _probe import machine_probe

from rodpump.cli import int_in, run_script, script_parser
from rodpump.config import load_preset, params_to_toml
from rodpump.errors import ParameterError
from rodpump.fleet.analyze import analyze_pending
from rodpump.fleet.ingest import ingest
from rodpump.fleet.store import open_store
from rodpump.simulator.simulation import simulate
from rodpump.states.measurement import measure_card


def write_cards(folder: Path, wells: int, cards: int):
    runs = {n: simulate(load_preset(n)) for n in ("seed-default", "deep-tapered")}
    t0 = dt.datetime(2026, 1, 1)
    names = list(runs)
    for i in range(wells):
        name = f"B-{i:04d}"
        r = runs[names[i % 2]]
        c = r.last_cycle
        d = folder / name
        d.mkdir(parents=True)
        for k in range(cards):
            m = measure_card(c["polished_rod_position_m"], c["polished_rod_load_N"],
                             c["t_s"] - c["t_s"][0], seed=i * 100003 + k)
            t = t0 + dt.timedelta(hours=6 * k)
            (d / f"{name}_{t:%Y-%m-%dT%H-%M-%S}.csv").write_text(
                f"SPM: {r.summary.spm:.3f}\nposition_m,load_N\n" + "\n".join(
                    f"{a:.4f},{b:.1f}" for a, b in zip(m.position_m, m.load_N, strict=True)))
    return {f"B-{i:04d}": load_preset(names[i % 2]) for i in range(wells)}


def _clock():
    return time.perf_counter(), time.process_time()


def _since(t0):
    """(wall, CPU of this process) seconds since ``t0``."""
    return time.perf_counter() - t0[0], time.process_time() - t0[1]


def baseline(folder, params, n_files=200, n_cards=60):
    """CPU seconds per card of the previous per-card paths, in this process: the general
    text reader (per-cell sniffing) and ``analyze_card`` one card at a time."""
    import rodpump.measured.text as text
    from rodpump.analysis import analyze_card
    from rodpump.measured import read_measured

    files = sorted(folder.rglob("*.csv"))[:n_files]
    fast = getattr(text, "_plain_csv_table", None)
    text._plain_csv_table = lambda _t: None
    try:
        t0 = _clock()
        ms = [read_measured(f) for f in files]
        read = _since(t0)[1] / len(files)
    finally:
        text._plain_csv_table = fast
    p = params[files[0].parent.name]
    analyze_card(ms[0].position_m, ms[0].load_N, p, spm=ms[0].meta["spm"])
    t0 = _clock()
    for m in ms[:n_cards]:
        analyze_card(m.position_m, m.load_N, p, spm=m.meta["spm"])
    pump = _since(t0)[1] / min(n_cards, len(ms))
    return read, pump


def run(db, folder, params, label, pump=True, workers=0, base=None):
    """Ingest into a fresh store, then analyse (with the wave-equation pump card when
    ``pump``: the wells registered with their equipment); prints wall and CPU figures."""
    st = open_store(db)
    if pump:
        for w, p in params.items():
            st.add_well(w, params_to_toml(p))
    t0 = _clock()
    rep = ingest(st, [folder], workers=workers)
    w_ing, c_ing = _since(t0)
    t0 = _clock()
    a = analyze_pending(st, pump_cards=pump)
    w_an, c_an = _since(t0)
    n = rep.added
    st.close()
    what = "with pump cards" if pump else "without pump cards"
    print(f"{label}: ingest {n} cards {w_ing:.1f} s wall, {c_ing:.1f} s CPU "
          f"({n / c_ing:.0f} cards per CPU-second; "
          f"{'one process' if not workers else f'{workers} reading processes (CPU of the main one)'})")
    print(f"{label}: analysis {what} {a.analysed} cards {w_an:.1f} s wall, {c_an:.1f} s CPU "
          f"({a.analysed / c_an:.0f} cards per CPU-second)")
    if not workers:
        per_card = (c_ing + c_an) / n
        print(f"  projection, 100,000 cards on 2 cores ({what}, CPU time split over 2 "
              f"cores): {100000 * per_card / 2 / 60:.1f} min (target < 10 min)")
        if base is not None and pump:
            print(f"  vs the per-card paths in this process: reading {base[0] * 1e3:.1f} -> "
                  f"{c_ing / n * 1e3:.1f} ms per card (ingest, store included; "
                  f"{base[0] * n / c_ing:.1f}x), pump card {base[1] * 1e3:.1f} ms per card "
                  f"one by one (analysis now {c_an / a.analysed * 1e3:.1f} ms per card with "
                  f"the diagnosis)")


def main():
    ap = script_parser()
    ap.add_argument("--wells", type=int_in(1, 100000), default=20)
    ap.add_argument("--cards", type=int_in(1, 1_000_000), default=100)
    ap.add_argument("--pg", default=os.environ.get("RODPUMP_TEST_PG_URL"))
    ap.add_argument("--readers", type=int_in(0, 64), default=0,
                    help="also ingest with this many reading processes")
    ap.add_argument("--stream", default=None,
                    help="the folder of 'rodpump fleet emulate' (population wells, with "
                         "rod-tubing friction) instead of the two presets' cards")
    a = ap.parse_args()
    if a.stream and not (Path(a.stream) / "wells").is_dir():
        raise ParameterError(f"--stream = {a.stream!r} is not the folder of a "
                             f"'rodpump fleet emulate' run (no wells/ folder in it)")
    probe0 = machine_probe()
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        if a.stream:
            import tomllib

            from rodpump.config import params_from_dict
            src = Path(a.stream)
            params = {f.stem: params_from_dict(tomllib.loads(f.read_text()))
                      for f in sorted((src / "wells").glob("*.toml"))}
            import shutil

            for w in params:
                shutil.copytree(src / w, d / "in" / w)
            if not params:
                raise ParameterError(f"--stream = {a.stream!r}: its wells/ folder holds no "
                                     f"well (WELL.toml)")
            print(f"stream {src}: {len(params)} wells")
        else:
            t = time.perf_counter()
            params = write_cards(d / "in", a.wells, a.cards)
            print(f"wrote {a.wells * a.cards} cards in {time.perf_counter() - t:.1f} s")
        base = baseline(d / "in", params)
        run(d / "fleet.sqlite", d / "in", params, "SQLite", pump=True, base=base)
        run(d / "fleet1.sqlite", d / "in", params, "SQLite", pump=False)
        if a.readers:
            run(d / "fleet2.sqlite", d / "in", params, f"SQLite, {a.readers} readers",
                pump=False, workers=a.readers)
        if a.pg:
            from sqlalchemy import create_engine, text

            e = create_engine(a.pg)
            with e.begin() as c:
                c.execute(text("DROP SCHEMA public CASCADE"))
                c.execute(text("CREATE SCHEMA public"))
            e.dispose()
            run(a.pg, d / "in", params, "PostgreSQL", pump=True)
    print(f"machine_probe real-time multiple: {probe0} before, {machine_probe()} after; "
          f"load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    sys.exit(run_script(main))
