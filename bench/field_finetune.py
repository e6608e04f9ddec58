"""Training on labelled field cards (a user feature), scored honestly by cross-validation
on the real dev cards, APART from the sim-only score.

    PYTHONPATH=src nice -n 10 python bench/field_finetune.py [--classes 12] [--data SIMSET]

When ``../shared/field-cards/k5-dev.ts`` exists (or ``--cards FILE``), prints for the nine
common pump states (``--classes 12``: the twelve classes of the set):

(a) 5-fold stratified CV on the cards of a card model trained on the field cards only;
(b) the same, each fold trained on the simulated training set of the shipped models
    (``/tmp/rp4/train`` if present, else ``--data``; ``--sim-per-state N`` keeps N samples
    a state, whole wells, for time) plus the other folds' field cards, the field cards
    weighted so a state's field cards weigh as much as its simulated samples
    (``--field-weight W``: W each);
(c) the shipped sim-only model (``builtin:card``; ``builtin:card-12`` with 12 classes) on
    all the cards -- the product's score (bench/field_realism.py), not a CV figure.

Accuracy is given over the cards the input checks take and, as field_realism counts it,
over all the cards with the refused ones (cards that do not close) counted wrong.  Each
fold trains through :func:`rodpump.diagnosis.training.cross_validate`, i.e. the same
path as ``rodpump diagnose evaluate --field-cards K5 --label-map FIELD_LABELS --cv 5``.
The cards are read from ../shared and never copied into the repository.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from field_realism import ABBREV, cards_or_say, log  # noqa: E402

from rodpump.cli import float_in, int_in, run_script, script_parser


def sim_subset(sim, per_state, seed):
    """``sim`` inputs keeping at most ``per_state`` samples a state, by whole wells."""
    X, y, g, man = sim
    rng = np.random.default_rng(seed)
    keep = np.zeros(len(y), bool)
    for s in np.unique(y):
        wells = rng.permutation(np.unique(g[y == s]))
        n = 0
        for w in wells:
            sel = (y == s) & (g == w)
            if n >= per_state:
                break
            keep |= sel
            n += int(sel.sum())
    man = dict(man, sim_per_state=per_state)
    return X[keep], y[keep], g[keep], man


def row(name, res, n_all, states):
    acc_all = res["accuracy"] * res["n"] / n_all
    rec = " | ".join(f"{res['recall'].get(s, float('nan')):.2f}" for s in states)
    return (f"| {name} | {res['accuracy']:.3f} | {acc_all:.3f} | {res['coverage']:.2f} | "
            f"{rec} |")


def main(argv=None):
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--cards", help="the .ts file of real cards (default: "
                    "../shared/field-cards/k5-dev.ts)")
    ap.add_argument("--classes", type=int_in(9, 12), default=9, choices=(9, 12))
    ap.add_argument("--data", help="simulated set for (b) when /tmp/rp4/train is absent")
    ap.add_argument("--sim-per-state", type=int_in(0, 10_000_000), default=0, help="keep at most N simulated "
                    "samples a state (whole wells; 0: all)")
    ap.add_argument("--field-weight", type=float_in(0, 1e6, lo_open=True), default=None)
    ap.add_argument("--cv", type=int_in(2, 50), default=5)
    ap.add_argument("--seed", type=int_in(0, 2**32 - 1), default=0)
    ap.add_argument("--out", default="/tmp/rodpump-finetune")
    a = ap.parse_args(argv)

    path = cards_or_say(a.cards, "field_finetune")
    if path is None:
        return 0
    from rodpump.diagnosis.api import resolve_model
    from rodpump.diagnosis.evaluate import evaluate_model
    from rodpump.diagnosis.field_cards import read_field_cards
    from rodpump.diagnosis.training import cross_validate, sim_inputs
    from rodpump.states.realism import NINE_STATES, TWELVE_STATES

    states = list(NINE_STATES if a.classes == 9 else TWELVE_STATES)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    fc = read_field_cards(path, label_map="FIELD_LABELS", states=",".join(states),
                          min_per_state=a.cv, log=log)
    n_all = fc.n + len(fc.refused)
    report = {"cards": str(path), "cards_sha256": fc.sha256, "classes": a.classes,
              "n_cards": n_all, "n_refused": len(fc.refused), "cv": a.cv, "seed": a.seed}
    log(f"(a) {a.cv}-fold CV, field cards only")
    ra = cross_validate(fc, a.cv, seed=a.seed, log=log)
    report["field_only"] = ra
    data = Path("/tmp/rp4/train") if Path("/tmp/rp4/train").is_dir() else (
        Path(a.data) if a.data else None)
    rb = None
    if data is not None:
        log(f"(b) {a.cv}-fold CV, simulated set {data} + field cards")
        sim = sim_inputs(data, "card", ",".join(states), log=log)
        if a.sim_per_state:
            sim = sim_subset(sim, a.sim_per_state, a.seed)
        log(f"    {len(sim[1])} simulated records of {len(np.unique(sim[2]))} wells")
        rb = cross_validate(fc, a.cv, sim=sim, seed=a.seed, field_weight=a.field_weight,
                            log=log)
        report["sim_plus_field"] = rb
        report["sim_set"] = str(data)
    else:
        log("(b) skipped: no simulated set (/tmp/rp4/train or --data)")
    name = "builtin:card" if a.classes == 9 else "builtin:card-12"
    m = resolve_model(name, "card")
    rc = evaluate_model(m, fc.X, fc.y)
    report["sim_only_model"] = {"model": name, **rc}
    hdr = " | ".join(ABBREV[s] for s in states)
    print(f"\n== {len(states)} states, {n_all} real cards of {path.name} ({len(fc.refused)} "
          "refused: they do not close) ==")
    print(f"| model | accuracy (scored cards) | accuracy (all, refused wrong) | coverage | "
          f"{hdr} |")
    print("|---" * (4 + len(states)) + "|")
    print(row(f"(a) field cards only, {a.cv}-fold CV", ra, n_all, states))
    if rb is not None:
        w = "per-state weight" if a.field_weight is None else f"weight {a.field_weight:g}"
        print(row(f"(b) simulated set ({len(sim[1])} records) + field cards ({w}), "
                  f"{a.cv}-fold CV", rb, n_all, states))
    print(row(f"(c) {name}, sim-only (not CV: never trained on cards)", rc, n_all, states))
    report["wall_s"] = time.time() - t0
    f = out / f"finetune-{a.classes}.json"
    f.write_text(json.dumps(report, indent=1, default=float) + "\n")
    print(f"\nnumbers in {f}; {report['wall_s']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(run_script(main))
