"""Rebuild the shipped known-well model and its held-out report.

    nice -n 10 python scripts/diagnosis_known_well.py --train-dir TRAIN_SET \
        --test-dir HELDOUT_SET --cache /tmp/known-well-cache \
        --steps references,test,model --out docs/diagnosis/known-well \
        --model-out src/rodpump/diagnosis/models/known_well.json.gz

Steps (``--steps``, comma-separated), on :mod:`rodpump.diagnosis.known_well_training`:

* ``references``: simulate and cache the normal cycle of every well of the sets per design
  uncertainty level (``--cache DIR``; resumable);
* ``test``: fit on all of ``--train-dir`` per level, evaluate ``--test-dir`` once, write
  ``--out/<level>/metrics.json`` + ``confusion.png`` and ``--out/summary.json`` (the figures
  of docs/diagnosis.md "How accurate it is");
* ``model``: fit on all of ``--train-dir`` at ``--model-level`` (nominal) and export
  ``--model-out`` (the model ``rodpump diagnose predict --source power --well SPEC`` uses).

The choices (level, model kind, iterations, design draws) were made on a split by well of
the training set: docs/studies/known_well_validation.py.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from rodpump.cli import int_in, run_script, script_parser
from rodpump.diagnosis import known_well_training as K
from rodpump.diagnosis.reference import UNCERTAINTY


def log(s):
    print(f"[{time.strftime('%H:%M:%S')}] {s}", file=sys.stderr, flush=True)


def main(argv=None):
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--train-dir", required=True)
    ap.add_argument("--test-dir")
    ap.add_argument("--cache", default="/tmp/known-well-cache")
    ap.add_argument("--levels", default="exact,nominal,large")
    ap.add_argument("--steps", default="references,test,model")
    ap.add_argument("--kind", default="gbm", help="svm or gbm")
    ap.add_argument("--out", default="docs/diagnosis/known-well")
    ap.add_argument("--model-out")
    ap.add_argument("--model-level", default="nominal")
    ap.add_argument("--max-wells", type=int_in(1, 10_000_000))
    ap.add_argument("--signals", default="measured", help="measured (the wattmeter records, "
                    "default) or true (the simulator's curves)")
    ap.add_argument("--augment", type=int_in(1, 20), default=1, help="wattmeter realisations per "
                    "training sample (default 1: the set's own)")
    ap.add_argument("--max-iter", type=int_in(1, 100000), default=150, help="gbm boosting iterations")
    ap.add_argument("--train-draws", type=int_in(1, 1000), default=1, help="reference draws per training "
                    "well for the uncertain levels (default 1)")
    ap.add_argument("--groups", help="feature groups (default: all of KNOWN_WELL_GROUPS)")
    a = ap.parse_args(argv)
    levels = [s for s in a.levels.split(",") if s]
    grid = K.grid(a.kind, a.max_iter)
    gkw = {"groups": tuple(a.groups.split(","))} if a.groups else {}
    steps = set(a.steps.split(","))
    from rodpump.dataset import read_manifest

    for opt, d in (("--train-dir", a.train_dir), ("--test-dir", a.test_dir)):
        if d is not None:
            read_manifest(Path(d), opt)  # a generated set: one line, not a traceback later
    from rodpump.diagnosis.evaluate import confusion_png, evaluate_model, metrics
    from rodpump.diagnosis.features_known_well import known_well_rows
    from rodpump.io import write_json

    if "references" in steps:
        extra = [f"{lv}#{k}" for lv in levels if K.base_level(lv) != "exact"
                 for k in range(1, a.train_draws)]
        K.build_references(a.train_dir, a.cache, levels + extra, a.max_wells, log)
        if a.test_dir:
            K.build_references(a.test_dir, a.cache, levels, a.max_wells, log)
    if "test" in steps:
        out = Path(a.out)
        test_sum = {}
        for lv in levels:
            M, R, y, w, _ = K.train_set(a.train_dir, a.cache, lv, a.signals, a.augment, a.train_draws)
            m = K.fit(M, R, y, w, a.kind, min_coverage=0.95,
                      grid=grid, **gkw)
            Mt, Rt, yt, wt, ybad, _, _ = K.load_set(a.test_dir, a.cache, lv, a.signals)
            res = evaluate_model(m, known_well_rows(Mt, Rt), yt)
            # the samples of wells whose normal reference did not settle count as errors
            P = m.predict_proba(known_well_rows(Mt, Rt))
            best = np.asarray(m.classes, dtype=object)[np.argmax(P, axis=1)]
            allm = metrics(np.concatenate([yt, ybad]),
                           np.concatenate([best, np.full(len(ybad), "uncertain")]))
            res.update(level=lv, uncertainty=UNCERTAINTY[K.base_level(lv)].to_dict(), kind=a.kind,
                       n_without_reference=int(len(ybad)), data=str(a.test_dir),
                       train=str(a.train_dir),
                       with_unreferenced_as_errors={"n": allm["n"],
                                                    "macro_recall": allm["macro_recall"],
                                                    "accuracy": allm["accuracy"]})
            (out / lv).mkdir(parents=True, exist_ok=True)
            write_json(out / lv / "metrics.json", res)
            confusion_png(res, out / lv / "confusion.png",
                          f"known-well {a.kind}, design {lv}, on {Path(a.test_dir).name}")
            log(f"test {lv}: macro recall {res['macro_recall']:.3f} accuracy "
                f"{res['accuracy']:.3f} coverage {res['coverage']:.2f} on {res['n']}")
            test_sum[lv] = {k: res[k] for k in ("macro_recall", "accuracy", "coverage", "n",
                                                 "n_without_reference",
                                                 "with_unreferenced_as_errors")}
            test_sum[lv]["recall"] = res["recall"]
        write_json(out / "summary.json", test_sum)
    if "model" in steps and a.model_out:
        M, R, y, w, _ = K.train_set(a.train_dir, a.cache, a.model_level, a.signals, a.augment,
                                     a.train_draws)
        m = K.fit(M, R, y, w, a.kind, min_coverage=0.95,
                  grid=grid, **gkw,
                manifest={"training_set": str(a.train_dir),
                          "training_manifest_sha256": K.training_hash(a.train_dir),
                          "training_physics_hash": json.loads(
                              (Path(a.train_dir) / "manifest.json").read_text())["physics_hash"],
                          "design_uncertainty": UNCERTAINTY[a.model_level].to_dict(),
                          "references": "normal cycle of each training well, one draw of "
                                        f"the {a.model_level} design uncertainty"})
        m.export(a.model_out)
        log(f"wrote {a.model_out} ({Path(a.model_out).stat().st_size / 1e6:.2f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(run_script(main))
