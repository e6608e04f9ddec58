"""Fit the card-kind test (surface or pump card?) shipped in src/rodpump/diagnosis/models/card_kind.json.gz.

    # two generated sets of other wells (another seed), e.g. the training and held-out
    # sets that scripts/train_builtin_models.py makes (steps 1-2) in its --workdir:
    rodpump dataset generate --n 5000 --seed 9 --out /tmp/rodpump-builtin/train
    rodpump dataset generate --n 1000 --seed 10 --out /tmp/rodpump-builtin/test
    PYTHONPATH=src python scripts/train_card_kind.py --train-dir /tmp/rodpump-builtin/train \
        --test-dir /tmp/rodpump-builtin/test \
        [--out src/rodpump/diagnosis/models/card_kind.json.gz] \
        [--report docs/diagnosis/card_kind.json] [--seed 9]

See :mod:`rodpump.diagnosis.card_kind` for the physics.  Cards of the TRAINING set, labelled
by kind (nothing about states is learned):

* surface: every sample's measured surface card (``meas_position_m, meas_load_N``: the field
  sensor models), all 18 states;
* pump: for the states that leave a pump card (not rod parting, flowing well, ...: see
  ``PUMP_STATES``), the stored pump card (plunger position, fluid load ``A_pl (P_d - P)``)
  and the pump card :func:`rodpump.analysis.analyze_card` computes from the measured
  surface card with the well's design, in the fluid-load convention and as the true axial
  force of the bottom rod (negative on the downstroke: the vendors' convention).

The L2 strength C is chosen on a split BY WELL of the training set (a quarter of its wells
held out); the test is then refitted on all training wells and scored ONCE on the test set
(other wells), per card kind and on the hard cases: shallow fast wells whose surface minimum
approaches zero, rod-parting surface cards, gas-locked pump cards.  The same report gives
the end-to-end answer (nine common states, macro recall) with the routing against a forced
kind.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from rodpump.cli import check_out_file_writable, int_in, run_script, script_parser

ROOT = Path(__file__).resolve().parents[1]
#: states whose pump card the pump-card model knows (scripts/train_pump_card_model.py)
PUMP_STATES = ("normal", "fluid_pound", "gas_interference", "gas_lock", "hitting_top",
               "hitting_bottom", "travelling_valve_leak", "standing_valve_leak",
               "double_valve_leak", "over_counterbalanced", "under_counterbalanced")
C_GRID = (0.01, 0.03, 0.1, 0.3, 1.0)


def cards_of(path, progress=True):
    """(rows, levels, is_pump, kind name, state, well, shallow-fast flag) of a set."""
    from rodpump.analysis import analyze_card
    from rodpump.config import params_from_dict
    from rodpump.dataset import load
    from rodpump.diagnosis.card_kind import load_level_ratios, pump_card_row
    from rodpump.errors import ParameterError, SimulationError

    df = load(path)
    out = {k: [] for k in ("row", "lev", "pump", "kind", "state", "well", "low_min", "sid")}
    bad = 0
    t0 = time.perf_counter()

    def add(x, F, kind, r, low_min):
        nonlocal bad
        try:
            row = pump_card_row(x, F)
            lev = load_level_ratios(x, F)
        except ParameterError:
            bad += 1
            return
        out["row"].append(row)
        out["lev"].append(lev)
        out["pump"].append(kind != "surface")
        out["kind"].append(kind)
        out["state"].append(str(r["state"]))
        out["well"].append(str(r["well_id"]))
        out["low_min"].append(low_min)
        out["sid"].append(str(r["sample_id"]))

    for i in range(len(df)):
        r = df.iloc[i]
        xs, Fs = np.asarray(r["meas_position_m"], float), np.asarray(r["meas_load_N"], float)
        Ft = np.asarray(r["load_N"], float)
        low_min = bool(Ft.min() < 0.1 * np.ptp(Ft))   # surface minimum near zero
        add(xs, Fs, "surface", r, low_min)
        if str(r["state"]) in PUMP_STATES:
            add(np.asarray(r["pump_position_m"]), np.asarray(r["pump_load_N"]), "pump_stored",
                r, low_min)
            try:
                a = analyze_card(xs, Fs, params_from_dict(json.loads(r["params"])), "gibbs",
                                 spm=float(r["spm"]), torque=False)
            except (ParameterError, SimulationError, ValueError):
                bad += 1
                continue
            add(a.pump_position_m, a.pump_load_N, "pump_analysed", r, low_min)
            add(a.pump_position_m, a.pump_rod_load_N, "pump_vendor", r, low_min)
        if progress and (i + 1) % 1000 == 0:
            print(f"  {path}: {i + 1}/{len(df)} samples ({time.perf_counter() - t0:.0f} s)",
                  file=sys.stderr)
    o = {k: np.asarray(v) for k, v in out.items()}
    o["refused"] = bad
    return o


def fit(F, y, C):
    from sklearn.linear_model import LogisticRegression
    from sklearn.preprocessing import StandardScaler

    sc = StandardScaler().fit(F)
    scale = np.where(sc.scale_ > 0, sc.scale_, 1.0)
    lr = LogisticRegression(C=C, max_iter=5000, class_weight="balanced")
    lr.fit((F - sc.mean_) / scale, y)
    return sc.mean_, scale, lr.coef_[0], float(lr.intercept_[0])


def errors(p_pump, d, thr=0.5):
    """Misrouted share per card kind and on the hard cases."""
    pred = p_pump >= thr
    wrong = pred != d["pump"]
    rep = {}
    for k in np.unique(d["kind"]):
        m = d["kind"] == k
        rep[str(k)] = {"n": int(m.sum()), "misrouted": float(wrong[m].mean())}
    hard = {"surface, minimum below 10 % of the range (shallow / fast wells)":
            (d["kind"] == "surface") & d["low_min"],
            "surface, rod parting": (d["kind"] == "surface") & (d["state"] == "rod_parting"),
            "surface, hitting bottom": (d["kind"] == "surface") & (d["state"] == "hitting_bottom"),
            "pump (analysed), gas lock": (d["kind"] == "pump_analysed") & (d["state"] == "gas_lock")}
    for k, m in hard.items():
        rep[k] = {"n": int(m.sum()), "misrouted": float(wrong[m].mean()) if m.any() else None}
    return rep


def end_to_end(p_pump, d, thr=0.5):
    """Nine-state answers on the test cards: routed by the test, or forced to one model.

    Macro recall of the best state (argmax) and coverage (answered, not "uncertain") per
    card kind; pump cards over the eight states a pump card shows (not rod parting)."""
    from rodpump.analysis.diagnose import pump_card_model
    from rodpump.diagnosis.api import builtin_model, diagnose_rows
    from rodpump.diagnosis.card_kind import COMMON_STATES, to_common_states
    from rodpump.diagnosis.model import UNCERTAIN

    nine = np.isin(d["state"], COMMON_STATES)
    rows = d["row"][nine]
    surf = diagnose_rows(builtin_model("card"), rows)
    pump = [to_common_states(x) for x in diagnose_rows(pump_card_model(), rows)]
    routed = [pu if p >= thr else su for p, su, pu in zip(p_pump[nine], surf, pump,
                                                           strict=True)]
    y, kind = d["state"][nine], d["kind"][nine]
    rep = {}
    for k in np.unique(kind):
        m = kind == k
        r = {}
        for name, ans in (("routed (auto)", routed), ("surface model", surf),
                          ("pump-card model", pump)):
            a = [ans[i] for i in np.nonzero(m)[0]]
            best = np.array([x.best_state for x in a])
            rec = {s: float(np.mean(best[y[m] == s] == s)) for s in np.unique(y[m])}
            r[name] = {"macro_recall": float(np.mean(list(rec.values()))),
                       "coverage": float(np.mean([x.state != UNCERTAIN for x in a])),
                       "recall": rec}
        rep[str(k)] = {"n": int(m.sum()), **r}
    return rep


def main(argv=None):
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--train-dir", required=True)
    ap.add_argument("--test-dir", required=True)
    ap.add_argument("--out", default=str(ROOT / "src/rodpump/diagnosis/models/card_kind.json.gz"))
    ap.add_argument("--report", default=str(ROOT / "docs/diagnosis/card_kind.json"))
    ap.add_argument("--seed", type=int_in(0, 2**32 - 1), default=9)
    args = ap.parse_args(argv)
    from rodpump.dataset import read_manifest

    for opt in ("--out", "--report"):  # before the training, not after it
        check_out_file_writable(opt, getattr(args, opt[2:]))
    read_manifest(Path(args.train_dir), "--train-dir")  # a generated set
    read_manifest(Path(args.test_dir), "--test-dir")  # a generated set

    from rodpump import __version__
    from rodpump.diagnosis.card_kind import GROUPS, LEVEL_NAMES, kind_feature_names, kind_features
    from rodpump.diagnosis.evaluate import split_by_well

    t0 = time.perf_counter()
    tr = cards_of(args.train_dir)
    Ftr = kind_features(tr["row"], tr["lev"])
    ytr = tr["pump"].astype(int)
    # choose C on a split by well of the training set
    hold = split_by_well(tr["well"], 0.25, args.seed)
    choice = {}
    for C in C_GRID:
        mean, scale, coef, b = fit(Ftr[~hold], ytr[~hold], C)
        p = 1 / (1 + np.exp(-np.clip(((Ftr[hold] - mean) / scale) @ coef + b, -50, 50)))
        e = errors(p, {k: v[hold] for k, v in tr.items() if k != "refused"})
        # balanced: mean misrouted share over the four kinds
        choice[C] = float(np.mean([e[k]["misrouted"] for k in
                                   ("surface", "pump_stored", "pump_analysed", "pump_vendor")]))
        print(f"  C = {C}: mean misrouted share on held-out training wells {choice[C]:.4f}",
              file=sys.stderr)
    C = min(choice, key=choice.get)
    mean, scale, coef, b = fit(Ftr, ytr, C)
    man = json.loads((Path(args.train_dir) / "manifest.json").read_text())
    names = kind_feature_names()
    assert len(names) == Ftr.shape[1]
    model = {"format": "rodpump-card-kind", "features": names, "groups": list(GROUPS),
             "level_features": list(LEVEL_NAMES), "mean": mean.tolist(),
             "scale": scale.tolist(), "coef": coef.tolist(), "intercept": b,
             "threshold": 0.5,
             "metadata": {"trained_by": "scripts/train_card_kind.py", "C": C,
                          "cv_by_well": {str(k): v for k, v in choice.items()},
                          "training_set": {"dir": str(args.train_dir),
                                           "config": man.get("config"),
                                           "physics_hash": man.get("physics_hash")},
                          "n_cards": {str(k): int((tr["kind"] == k).sum())
                                      for k in np.unique(tr["kind"])},
                          "package_version": __version__}}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    import gzip

    # mtime=0: the same fit gives the same bytes
    Path(args.out).write_bytes(gzip.compress((json.dumps(model) + "\n").encode(), mtime=0))
    # once on the held-out wells
    te = cards_of(args.test_dir)
    Fte = kind_features(te["row"], te["lev"])
    p = 1 / (1 + np.exp(-np.clip(((Fte - mean) / scale) @ coef + b, -50, 50)))
    rep = {"C": C, "cv_by_well": choice, "test": errors(p, te),
           "physical_rule_alone": {}}
    # the physical rule alone (lower level below 10 / 20 % of the range: pump) for comparison
    for thr in (0.1, 0.2):
        q = (te["lev"][:, 0] < thr).astype(float)
        rep["physical_rule_alone"][f"lower_level_ratio < {thr}"] = errors(q, te)
    rep["refused_cards"] = {"train": int(tr["refused"]), "test": int(te["refused"])}
    rep["end_to_end_nine_states"] = end_to_end(p, te)
    for k, v in rep["end_to_end_nine_states"].items():
        print(f"end to end, {k} cards (n {v['n']}): " + ", ".join(
            f"{nm} {v[nm]['macro_recall']:.3f} (coverage {v[nm]['coverage']:.2f})"
            for nm in ("routed (auto)", "surface model", "pump-card model")))
    Path(args.report).parent.mkdir(parents=True, exist_ok=True)
    Path(args.report).write_text(json.dumps(rep, indent=1) + "\n")
    for k, v in rep["test"].items():
        print(f"test {k}: n {v['n']} misrouted {v['misrouted']}")
    for k, v in rep["physical_rule_alone"].items():
        print(f"rule {k}: " + ", ".join(f"{kk} {vv['misrouted']:.3f}" for kk, vv in v.items()
                                        if vv["misrouted"] is not None))
    print(f"wrote {args.out}, {args.report} ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    sys.exit(run_script(main))
