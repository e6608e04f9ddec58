"""Train the pump-card classifier shipped in src/rodpump/analysis/models/pump_card.json.gz.

    PYTHONPATH=src python scripts/train_pump_card_model.py --data DATASET_DIR
        [--out src/rodpump/analysis/models/pump_card.json.gz]
        [--report docs/analysis/pump-card-model.json] [--test-fraction 0.25] [--seed 0]

DATASET_DIR is a ``rodpump.dataset`` folder; the shipped model is trained on the
training set of the built-in models (11790 samples of 3000 wells),

    rodpump dataset generate --n 12000 --seed 9 --states STATES --out DATASET_DIR
    python scripts/train_pump_card_model.py --data DATASET_DIR --min-coverage 0.95

with STATES the twelve card states (normal, gas interference, fluid pound, the three valve
leaks, hitting top and bottom, rod parting, tubing leak, heavy oil, flowing well) twice,
double_valve_leak once more and the six others once (every state of rodpump.states on the
random well population, 4 samples a well, the field measurement model on; its wells split
75 / 25 % into training and held-out wells here).
Nothing here is new machine learning: it is
rodpump.diagnosis's card pipeline (its features and ``fit_model``: SVM with
hyperparameters chosen by cross-validation grouped by well, abstention threshold from
out-of-fold probabilities) applied to *pump* cards instead of surface cards.

* Labels: the states that show at the pump (normal, fluid pound, gas interference, gas
  lock, hitting top/bottom, travelling/standing/double valve leak); over- and
  under-counterbalanced wells are normal at the pump and are labelled ``normal``; the
  others (rod parting -- the analysis assumes an intact string --, tubing leak, heavy
  oil, flowing well, sticking plunger, worn pump, unanchored tubing) are left out.
* Training inputs, training wells only: the pump cards the dataset stores
  (``pump_position_m``, ``pump_load_N``: the simulator's plunger position and fluid
  load) and, beside them, the same wells' pump cards computed by the analysis from their
  measured surface cards (what the tool sees in use: a model trained on the stored cards
  alone reached 0.48 accuracy on those, against 0.88 on stored cards -- filtering and
  noise soften the valve events, and the analysis sees a hitting plunger's impact force
  that the stored fluid load leaves out).  rodpump.diagnosis's feature groups without
  "ratios" (on a pump card, whose minimum is near zero, they measure the load offset).
* Held-out evaluation on other wells (a random ``--test-fraction`` of the wells, never
  seen in training): (a) on their stored pump cards, and (b) on the pump cards
  :func:`rodpump.analysis.analyze_card` computes from their *measured* surface cards
  (``meas_position_m``, ``meas_load_N``: sensor noise, gain, offset, filtering) -- the
  path ``rodpump analyze --diagnose`` takes.  Both are written to the report, with the
  surface-card model of rodpump.diagnosis on the same measured cards for comparison.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from rodpump.cli import check_out_file_writable, float_in, int_in, run_script, script_parser

ROOT = Path(__file__).resolve().parents[1]
PUMP_STATES = ("normal", "fluid_pound", "gas_interference", "gas_lock", "hitting_top",
               "hitting_bottom", "travelling_valve_leak", "standing_valve_leak",
               "double_valve_leak")
AS_NORMAL = ("over_counterbalanced", "under_counterbalanced")
#: card feature groups of rodpump.diagnosis used: not "ratios" (range/max and min/max
#: load), which on a pump card (minimum near zero) measure the load-cell offset
GROUPS = ("profile", "fourier", "physics")


def _labelled(df):
    y = df["state"].astype(str).to_numpy(dtype=object)
    y = np.where(np.isin(y, AS_NORMAL), "normal", y)
    keep = np.isin(y, PUMP_STATES)
    return df[keep].reset_index(drop=True), y[keep]


def _analysed_pump_cards(df):
    """Pump cards from the measured surface cards by the wave equation (Gibbs)."""
    from rodpump.analysis import analyze_card
    from rodpump.config import params_from_dict
    from rodpump.errors import ParameterError, SimulationError

    out, ok = [], []
    for i in range(len(df)):
        r = df.iloc[i]
        try:
            p = params_from_dict(json.loads(r["params"]))
            a = analyze_card(np.asarray(r["meas_position_m"]), np.asarray(r["meas_load_N"]),
                             p, "gibbs", spm=float(r["spm"]), torque=False)
            out.append((a.pump_position_m, a.pump_load_N))
            ok.append(True)
        except (ParameterError, SimulationError, ValueError) as e:
            print(f"  sample {r['sample_id']}: analysis refused ({e})", file=sys.stderr)
            out.append(None)
            ok.append(False)
    return out, np.asarray(ok)


def main(argv=None):
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True, help="rodpump.dataset folder")
    ap.add_argument("--out", default=str(ROOT / "src/rodpump/analysis/models/pump_card.json.gz"))
    ap.add_argument("--report", default=str(ROOT / "docs/analysis/pump-card-model.json"))
    ap.add_argument("--test-fraction", type=float_in(0, 1, lo_open=True, hi_open=True), default=0.25)
    ap.add_argument("--seed", type=int_in(0, 2**32 - 1), default=0)
    ap.add_argument("--min-coverage", type=float_in(0, 1), default=0.0, help="the abstention answers "
                    "at least this share of the out-of-fold cards (the shipped model: 0.95)")
    args = ap.parse_args(argv)
    from rodpump.dataset import read_manifest

    for opt in ("--out", "--report"):  # before the training, not after it
        check_out_file_writable(opt, getattr(args, opt[2:]))
    read_manifest(Path(args.data), "--data")  # a generated set

    from rodpump.analysis.diagnose import mid_upstroke_start
    from rodpump.dataset import load
    from rodpump.diagnosis import predict
    from rodpump.diagnosis.api import diagnose_rows
    from rodpump.diagnosis.evaluate import metrics, split_by_well
    from rodpump.diagnosis.features import card_row
    from rodpump.diagnosis.model import fit_model, save
    from rodpump.errors import ParameterError

    t0 = time.perf_counter()
    df, y = _labelled(load(args.data))
    well = df["well_id"].to_numpy()
    test = split_by_well(well, args.test_fraction, args.seed)
    print(f"{len(df)} samples of {len(np.unique(well))} wells; held out "
          f"{len(np.unique(well[test]))} wells ({int(test.sum())} samples)", file=sys.stderr)
    rows, good = [], []
    for a, b in zip(df["pump_position_m"], df["pump_load_N"], strict=True):
        try:
            rows.append(card_row(*mid_upstroke_start(a, b)))
            good.append(True)
        except ParameterError:      # a stored pump card that does not close (drift)
            good.append(False)
    good = np.asarray(good)
    bad_states = {str(s): int(n) for s, n in zip(*np.unique(y[~good], return_counts=True),
                                                  strict=True)}
    print(f"  {int((~good).sum())} stored pump cards do not close and are left out: "
          f"{bad_states}", file=sys.stderr)
    df, y, well, test = df[good].reset_index(drop=True), y[good], well[good], test[good]
    X = np.array(rows)
    # the same wells' pump cards as the analysis computes them from the measured surface
    # cards (what `rodpump analyze --diagnose` sees: sensor noise, filtering, offsets, the
    # impact force of a hitting plunger, the wave equation's own smoothing)
    cards, ok = _analysed_pump_cards(df)
    Xa_all = np.full_like(X, np.nan)
    for i, c in enumerate(cards):
        if c is not None:
            try:
                Xa_all[i] = card_row(*mid_upstroke_start(c[0], c[1]))
            except ParameterError:
                ok[i] = False
    tr_a = ~test & ok
    Xt = np.vstack([X[~test], Xa_all[tr_a]])
    yt = np.concatenate([y[~test], y[tr_a]])
    wt = np.concatenate([well[~test], well[tr_a]])
    print(f"  training on {int((~test).sum())} stored + {int(tr_a.sum())} analysed pump cards",
          file=sys.stderr)
    model = fit_model(Xt, yt, wt, source="card", kind="svm", groups=GROUPS,
                      min_coverage=args.min_coverage,
                      progress=lambda s: print("  " + s, file=sys.stderr))
    print(f"  fitted in {time.perf_counter() - t0:.0f} s", file=sys.stderr)

    def score(rows, truth):
        d = diagnose_rows(model, rows)
        P = np.array([[x.probabilities[c] for c in model.classes] for x in d])
        return metrics(truth, [x.state for x in d], P=P, classes=model.classes)

    m_stored = score(X[test], y[test])
    te_a = test & ok
    ya = y[te_a]
    m_analysed = score(Xa_all[te_a], ya)
    # the surface-card model of rodpump.diagnosis on the same measured surface cards
    dt = df[te_a].reset_index(drop=True)
    sd = [predict(position_m=np.asarray(dt["meas_position_m"][i]),
                  load_N=np.asarray(dt["meas_load_N"][i]), source="card")
          for i in range(len(dt))]
    labels_sd = sorted(set(s.best_state for s in sd) | set(ya))
    m_surface = metrics(ya, [s.state for s in sd],
                        P=np.array([[s.probabilities.get(c, 0.0) for c in labels_sd]
                                    for s in sd]), classes=labels_sd)
    # a like-for-like comparison: the surface-card model has no gas_lock class
    common = ya != "gas_lock"
    d_pc = diagnose_rows(model, Xa_all[te_a][common])
    P_pc = np.array([[x.probabilities[c] for c in model.classes] for x in d_pc])
    m_pc_common = metrics(ya[common], [x.state for x in d_pc], P=P_pc, classes=model.classes)
    sd_c = [s for s, c in zip(sd, common, strict=True) if c]
    m_sd_common = metrics(ya[common], [s.state for s in sd_c],
                          P=np.array([[s.probabilities.get(c, 0.0) for c in labels_sd]
                                      for s in sd_c]), classes=labels_sd)
    manifest = json.loads((Path(args.data) / "manifest.json").read_text())
    model.metadata.update({
        "trained_on": "pump cards stored by rodpump.dataset (pump_position_m, pump_load_N) "
                      "and the analysis' pump cards from the measured surface cards "
                      "(meas_position_m, meas_load_N), training wells only",
        "training_set": {"dataset_config": manifest.get("config"),
                         "physics_hash": manifest.get("physics_hash"),
                         "labels": list(PUMP_STATES), "as_normal": list(AS_NORMAL)},
        "held_out": {"wells": int(len(np.unique(well[test]))), "samples": int(test.sum()),
                     "stored_pump_cards": {k: m_stored[k] for k in
                                           ("accuracy", "macro_recall", "coverage",
                                            "accuracy_answered")},
                     "analysed_from_measured_surface_cards": {
                         k: m_analysed[k] for k in ("accuracy", "macro_recall", "coverage",
                                                    "accuracy_answered")}},
        "trained_by": "scripts/train_pump_card_model.py",
    })
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    save(model, args.out)
    rep = {"left_out_not_closed": bad_states,
           "held_out_stored_pump_cards": m_stored,
           "held_out_pump_cards_from_measured_surface_cards": m_analysed,
           "surface_card_model_on_the_same_measured_cards": m_surface,
           "without_gas_lock": {"pump_card_model": m_pc_common,
                                "surface_card_model": m_sd_common},
           "model": {k: model.metadata[k] for k in ("classes", "counts", "n_samples", "n_wells",
                                                    "hyperparameters", "cv_balanced_accuracy",
                                                    "abstention")},
           "data": str(args.data), "dataset_config": manifest.get("config")}
    Path(args.report).parent.mkdir(parents=True, exist_ok=True)
    Path(args.report).write_text(json.dumps(rep, indent=1, default=str) + "\n")
    for name, m in (("stored pump cards", m_stored), ("analysed pump cards", m_analysed),
                    ("surface-card model, same cards", m_surface),
                    ("analysed pump cards, no gas_lock", m_pc_common),
                    ("surface-card model, no gas_lock", m_sd_common)):
        print(f"held out, {name}: accuracy {m['accuracy']:.3f} macro recall "
              f"{m['macro_recall']:.3f} coverage {m.get('coverage', float('nan')):.3f} "
              f"accuracy answered {m.get('accuracy_answered', float('nan')):.3f}")
    print(f"wrote {args.out}, {args.report} ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    sys.exit(run_script(main))
