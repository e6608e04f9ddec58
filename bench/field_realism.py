"""Realism of the simulated surface cards against real field cards, and the sim-trained
card model's score on them.

    # the shipped card model on the dev cards (+ 60 simulated wells for the statistics;
    # --sim-wells 0: no simulation, the real cards' statistics and the score only)
    PYTHONPATH=src nice -n 10 python bench/field_realism.py [--model builtin:card]
        [--sim-wells N]

    # the calibration loop: N wells simulated with the CURRENT physics, population and
    # measurement chain, a card model trained on them as the shipped one is, scored
    PYTHONPATH=src nice -n 10 python bench/field_realism.py --quick 300 [--classes 12]
        [--seed 5] [--workers 2] [--data DIR] [--remeasure] [--out /tmp/rodpump-realism]

Reads ``../shared/field-cards/k5-dev.ts`` (or ``--cards FILE``, or $RODPUMP_FIELD_CARDS);
when it is absent it says so and exits 0.  The cards are only measured and scored here,
never trained on.

Prints, per real class (the 12 field labels mapped to the project's states by
:data:`rodpump.states.realism.FIELD_LABELS`), the card-shape statistics of
:func:`rodpump.states.realism.card_stats` as median [IQR] real vs simulated, then the
model's recall per class and its confusion on the real cards over the nine common states
(and all 12 when the model knows them; a nine-state model's answers to the three other
classes are shown apart).  Accuracy is the forced answer (most probable state);
coverage and accuracy answered are given with the model's abstention too.
Writes ``realism.json`` (all numbers) and one overlay figure per class (real vs
simulated cards on the unit square) to ``--out`` (default /tmp/rodpump-realism, outside
the tracked tree).

``--quick N``: ``rodpump.dataset.generate`` of N wells x 4 samples (``--per-well``) of the
nine states (``--classes 12``: the twelve) with seed ``--seed``, cached in
``OUT/sim-<physics hash>-...`` (a changed simulator/population/state gives a new
folder), then the card model trained as ``scripts/train_builtin_models.py`` step 5 trains
the shipped one (``diagnose train --source card --kind svm --augment 3 --min-coverage
0.98 --states <those states>``; without its extra fast and slow wells, which the quick
loop leaves out for time), then scored.  ``--data DIR`` uses an existing generated set
instead; ``--remeasure`` draws every sample's field measurement again from its true
curves with the current :mod:`rodpump.states.measurement` (so a sensor-model change is
measured without simulating again).  About 300 wells take ~6-9 min on 2 shared cores.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from rodpump.cli import int_in, run_script, script_parser

ROOT = Path(__file__).resolve().parents[1]
#: the answer recorded for a card the input checks refuse (counted wrong)
REFUSED = "refused"
#: column heads of the confusion tables
ABBREV = {"normal": "normal", "gas_interference": "gas", "fluid_pound": "pound",
          "travelling_valve_leak": "TV", "standing_valve_leak": "SV", "double_valve_leak": "2V",
          "hitting_top": "top", "hitting_bottom": "bottom", "rod_parting": "parted",
          "tubing_leak": "tubing", "heavy_oil": "heavy", "flowing_well": "flow",
          REFUSED: "refuse"}


def find_cards(arg):
    """The dev-card file: --cards (only it, when given), else $RODPUMP_FIELD_CARDS, else
    ../shared/field-cards/ of the repository (or of the folder holding its worktree)."""
    if arg:
        return Path(arg) if Path(arg).is_file() else None
    cands = []
    if os.environ.get("RODPUMP_FIELD_CARDS"):
        cands.append(os.environ["RODPUMP_FIELD_CARDS"])
    for up in (ROOT.parent, ROOT.parent.parent):
        cands.append(up / "shared" / "field-cards" / "k5-dev.ts")
    for c in cands:
        if c and Path(c).is_file():
            return Path(c)
    return None


def cards_or_say(arg, bench):
    """:func:`find_cards`, saying so when there are none (the bench then has nothing to do)."""
    path = find_cards(arg)
    if path is None:
        print(f"{bench}: no real field cards found (../shared/field-cards/k5-dev.ts; "
              "--cards FILE or $RODPUMP_FIELD_CARDS): nothing to measure.")
    return path


def log(msg):
    print(time.strftime("%H:%M:%S"), msg, file=sys.stderr, flush=True)


def train_fn():
    """The diagnosis package's train() (moved to diagnosis.training by some versions)."""
    try:
        from rodpump.diagnosis.training import train
    except ImportError:
        from rodpump.diagnosis.cli import train
    return train


def simulated_set(a, states, out):
    """Folder of a generated set of ``a.quick`` (or ``a.sim_wells``) wells of ``states``."""
    from rodpump.dataset import generate
    from rodpump.dataset.plan import physics_hash

    n_wells = a.quick or a.sim_wells
    tag = f"sim-{physics_hash()}-s{a.seed}-w{n_wells}x{a.per_well}-{len(states)}st"
    d = out / tag
    log(f"generating {n_wells * a.per_well} samples ({n_wells} wells) into {d}")
    t0 = time.time()
    rep = generate(n_wells * a.per_well, d, seed=a.seed, states=list(states),
                   workers=a.workers, per_well=a.per_well, progress=False)
    log(f"generated: {rep.n_samples} samples, {rep.n_failed} failed, "
        f"{rep.samples_per_min:.0f} samples/min this call ({time.time() - t0:.0f} s)")
    return d


def remeasured(samples, seed):
    """Every sample measured again from its true curves with the current sensor model."""
    from rodpump.diagnosis import data as D

    rows = D.augmented(samples, 1)
    out = []
    for i, r in enumerate(rows):
        m = D.remeasure(r, seed * 1_000_003 + i * 64, extra_noise=False)
        r = dict(r)
        for k in ("meas_position_m", "meas_load_N", "meas_power_t_s", "meas_power_W"):
            r[k] = m[k]
        out.append(r)
    return out


def sim_cards(samples):
    """(state, position_m, load_N) of the measured cards of ``samples``."""
    from rodpump.diagnosis import data as D

    out = []
    for r in D._rows(samples):
        m = D._measured(r, D.MEAS_CARD)
        if m is None:
            m = (D._get(r, D.POS_COLS, "position"), D._get(r, D.LOAD_COLS, "load"))
        out.append((str(r["state"]), np.asarray(m[0], float), np.asarray(m[1], float)))
    return out


def stats_by_state(cards):
    from rodpump.states.realism import card_stats

    by = defaultdict(list)
    for st, x, F in cards:
        try:
            by[st].append(card_stats(x, F))
        except Exception:  # a degenerate card (no stroke/load range): left out
            continue
    return by


def score(model, real):
    """Forced and abstaining answers of ``model`` on the real cards."""
    from rodpump.diagnosis.api import diagnose_rows
    from rodpump.diagnosis.data import card_matrix
    from rodpump.errors import ParameterError

    rows, ok = [], []
    for _, x, F in real:
        try:
            rows.append(card_matrix([{"position_m": x, "load_N": F}])[0])
            ok.append(True)
        except ParameterError:  # the input checks refuse it (e.g. a card that does not close)
            ok.append(False)
    d = iter(diagnose_rows(model, np.asarray(rows)) if rows else [])  # all refused: none
    forced, abst = [], []
    for k in ok:
        r = next(d) if k else None
        forced.append(r.best_state if k else REFUSED)
        abst.append(r.state if k else REFUSED)
    return forced, abst


def confusion_report(truth, pred, rows, cols, title):
    lines = [title]
    cnt = Counter(zip(truth, pred, strict=True))
    w = max(len(c) for c in rows) + 1
    ab = {c: ABBREV.get(c, c[:6]) for c in cols}
    lines.append(" " * w + " ".join(f"{ab[c]:>6}" for c in cols) + "  recall")
    rec = {}
    for t in rows:
        n = sum(cnt[(t, p)] for p in set(pred)) or 0
        r = cnt[(t, t)] / n if n else float("nan")
        rec[t] = r
        lines.append(f"{t:<{w}}" + " ".join(f"{cnt[(t, c)]:>6}" for c in cols)
                     + f"  {r:6.2f}")
    return "\n".join(lines), rec


def markdown_table(stats):
    """Medians real / simulated per class as a markdown table."""
    from rodpump.states.realism import STAT_NAMES

    keys = [k for k in STAT_NAMES if k != "corner_top_right"]
    out = ["| state | " + " | ".join(keys) + " |", "|---" * (len(keys) + 1) + "|"]
    for st, d in stats.items():
        cells = []
        for k in keys:
            r, s = d[k]["real"][0], d[k]["sim"][0]
            fmt = ".3f" if k == "hf_share" else ".2f"
            cells.append(f"{r:{fmt}} / " + (f"{s:{fmt}}" if s == s else "-"))
        out.append(f"| {st} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def overlay_figures(real, sim, states, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rodpump.states.realism import normalized

    paths = []
    rs = defaultdict(list)
    ss = defaultdict(list)
    for st, x, F in real:
        rs[st].append((x, F))
    for st, x, F in sim:
        ss[st].append((x, F))
    for st in states:
        fig, ax = plt.subplots(1, 2, figsize=(8, 3.6), sharey=True)
        for k, (name, cards) in enumerate((("real", rs[st]), ("simulated", ss[st]))):
            for x, F in cards[:12]:
                try:
                    u, f, _ = normalized(x, F)
                except Exception:
                    continue
                ax[k].plot(np.r_[u, u[:1]], np.r_[f, f[:1]], lw=0.8, alpha=0.6)
            ax[k].set_title(f"{st}: {name} ({len(cards)} cards, 12 shown)", fontsize=9)
            ax[k].set_xlabel("position / stroke [-]")
            ax[k].set_xlim(-0.02, 1.02)
            ax[k].set_ylim(-0.02, 1.02)
        ax[0].set_ylabel("load / range [-]")
        fig.tight_layout()
        p = out / f"overlay-{st}.png"
        fig.savefig(p, dpi=90)
        plt.close(fig)
        paths.append(p)
    return paths


def main(argv=None):
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--cards", help="the .ts file of real cards (default: "
                    "../shared/field-cards/k5-dev.ts)")
    ap.add_argument("--model", default="builtin:card", help="card model to score (file or "
                    "builtin:NAME); ignored with --quick")
    ap.add_argument("--quick", type=int_in(0, 100000), default=0,
                    help="N wells: simulate, train, score (default 0: score --model)")
    ap.add_argument("--classes", type=int_in(9, 12), default=9, choices=(9, 12))
    ap.add_argument("--seed", type=int_in(0, 2**32 - 1), default=5)
    ap.add_argument("--per-well", type=int_in(1, 1000), default=4)
    ap.add_argument("--workers", type=int_in(1, 1024), default=2)
    ap.add_argument("--sim-wells", type=int_in(0, 100000), default=60, help="wells simulated "
                    "for the statistics when scoring a given model (default 60; 0: score the "
                    "model only, no simulated statistics)")
    ap.add_argument("--data", help="an existing generated set (instead of simulating)")
    ap.add_argument("--remeasure", action="store_true", help="measure the set's true "
                    "curves again with the current sensor model")
    ap.add_argument("--augment", type=int_in(1, 20), default=3)
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument("--markdown", action="store_true", help="also print the medians as a "
                    "markdown table (real / simulated)")
    ap.add_argument("--out", default="/tmp/rodpump-realism")
    a = ap.parse_args(argv)
    from rodpump.errors import ParameterError

    # options that contradict each other are refused whether or not the cards are present
    if a.remeasure and not (a.data or a.quick or a.sim_wells):
        raise ParameterError("--remeasure with --sim-wells 0 has no simulated set to measure "
                             "again: give --data DIR or --sim-wells N (N >= 1)")
    path = cards_or_say(a.cards, "field_realism")
    if path is None:
        return 0
    from rodpump.diagnosis import data as D
    from rodpump.diagnosis.api import resolve_model
    from rodpump.io import make_output_folder
    from rodpump.states.realism import (
        FIELD_LABELS,
        NINE_STATES,
        STAT_NAMES,
        TWELVE_STATES,
        read_ts,
        summarize,
    )

    out = make_output_folder(a.out, "--out")
    cards = read_ts(path)
    unknown = sorted({lab for _, _, lab in cards} - set(FIELD_LABELS))
    if unknown:
        raise ParameterError(f"--cards = {str(path)!r}: unknown label(s) "
                             f"{', '.join(map(repr, unknown[:5]))}; the labels are "
                             f"{', '.join(FIELD_LABELS)}")
    real = [(FIELD_LABELS[lab], x, F) for x, F, lab in cards]
    if not real:
        raise ParameterError(f"--cards = {str(path)!r} holds no cards (a .ts file: header "
                             f"lines, @data, then one card a line)")
    log(f"{len(real)} real cards from {path}")
    states = NINE_STATES if a.classes == 9 else TWELVE_STATES
    t_start = time.time()
    if a.data:
        data = Path(a.data)
    elif a.quick or a.sim_wells:
        data = simulated_set(a, states if a.quick else TWELVE_STATES, out)
    else:
        data = None  # --sim-wells 0: the model's score only
        log("--sim-wells 0: no simulated set, the real cards' statistics and the score only")
    samples = D.load_samples(data) if data is not None else []
    if a.remeasure:
        log("measuring every sample again with the current sensor model")
        samples = remeasured(samples, a.seed)
    if a.quick:
        train = train_fn()
        mfile = out / f"quick-card-{data.name}{'-remeasured' if a.remeasure else ''}.json.gz"
        log(f"training the card model ({a.classes} states, augment {a.augment}) -> {mfile}")
        t0 = time.time()
        if a.remeasure:
            pq = out / "remeasured.parquet"
            D.write_samples(samples, pq)
            src = pq
        else:
            src = data
        model = train(src, mfile, source="card", kind="svm", states=",".join(states),
                      augment=a.augment, min_coverage=0.98, seed=a.seed, log=log)
        log(f"trained in {time.time() - t0:.0f} s")
        label = str(mfile)
    else:
        model = resolve_model(a.model, "card")
        label = a.model
    sim = sim_cards(samples)
    rst = stats_by_state(real)
    sst = stats_by_state(sim)

    report = {"cards": str(path), "model": label,
              "sim_set": None if data is None else str(data),
              "remeasured": bool(a.remeasure), "stats": {}, "n_real": len(real)}
    print("\n== card-shape statistics, median [IQR]: real | simulated "
          f"({'none: --sim-wells 0' if data is None else data.name}) ==")
    for st in TWELVE_STATES:
        print(f"\n{st}: {len(rst[st])} real, {len(sst.get(st, []))} simulated")
        report["stats"][st] = {}
        for k in STAT_NAMES:
            r = summarize([d[k] for d in rst[st]])
            s = summarize([d[k] for d in sst.get(st, [])])
            report["stats"][st][k] = {"real": r, "sim": s}
            print(f"  {k:<17} {r[0]:7.3f} [{r[1]:6.3f},{r[2]:6.3f}] | "
                  + ("-" if data is None else f"{s[0]:7.3f} [{s[1]:6.3f},{s[2]:6.3f}]"))

    if a.markdown:
        print("\n" + markdown_table(report["stats"]))
    forced, abst = score(model, real)
    classes = list(model.classes)
    truth = [t for t, _, _ in real]
    nine = [i for i, t in enumerate(truth) if t in NINE_STATES]
    tn = [truth[i] for i in nine]
    fn = [forced[i] for i in nine]
    an = [abst[i] for i in nine]
    acc9 = float(np.mean([p == t for p, t in zip(fn, tn, strict=True)]))
    sc = [(p, t) for p, t in zip(fn, tn, strict=True) if p != REFUSED]
    acc9_scored = float(np.mean([p == t for p, t in sc]))
    cov9 = float(np.mean([p in classes for p in an]))
    ans = [(p, t) for p, t in zip(an, tn, strict=True) if p in classes]
    acc9_ans = float(np.mean([p == t for p, t in ans])) if ans else float("nan")
    cols = [c for c in TWELVE_STATES if c in classes] + [c for c in classes
                                                          if c not in TWELVE_STATES] + [REFUSED]
    txt, rec9 = confusion_report(tn, fn, list(NINE_STATES), cols,
                                 f"\n== {label} on the real cards, nine states (rows real, "
                                 "columns answered, forced answer) ==")
    print(txt)
    print(f"nine-state accuracy {acc9:.3f} (forced; the {len(fn) - len(sc)} cards the input "
          f"checks refuse counted wrong), {acc9_scored:.3f} over the {len(sc)} scored cards")
    print(f"with abstention: coverage {cov9:.3f}, "
          f"accuracy answered {acc9_ans:.3f}; macro recall "
          f"{np.nanmean(list(rec9.values())):.3f}; min class recall "
          f"{min(rec9.values()):.2f} ({min(rec9, key=rec9.get)})")
    report.update(model_classes=classes, accuracy_nine=acc9, accuracy_nine_scored=acc9_scored,
                  n_refused_nine=len(fn) - len(sc), coverage_nine=cov9,
                  accuracy_answered_nine=acc9_ans, recall_nine=rec9)
    other = [i for i, t in enumerate(truth) if t not in NINE_STATES]
    if set(TWELVE_STATES) <= set(classes):
        acc12 = float(np.mean([forced[i] == truth[i] for i in range(len(truth))]))
        txt, rec12 = confusion_report(truth, forced, list(TWELVE_STATES), cols,
                                      "\n== twelve states ==")
        print(txt)
        print(f"12-state accuracy {acc12:.3f}; macro recall {np.nanmean(list(rec12.values())):.3f}")
        report.update(accuracy_twelve=acc12, recall_twelve=rec12)
    else:
        txt, _ = confusion_report([truth[i] for i in other], [forced[i] for i in other],
                                  list(TWELVE_STATES[9:]), cols,
                                  "\n== the three other real classes, answered by this "
                                  "nine-state model ==")
        print(txt)
    report["confusion"] = [[t, p] for t, p in zip(truth, forced, strict=True)]
    if not a.no_figures:
        figs = overlay_figures(real, sim, TWELVE_STATES, out)
        print(f"\n{len(figs)} overlay figures in {out}")
    report["wall_s"] = time.time() - t_start
    (out / "realism.json").write_text(json.dumps(report, indent=1, default=float) + "\n")
    print(f"numbers in {out / 'realism.json'}; {report['wall_s']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(run_script(main))
