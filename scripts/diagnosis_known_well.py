"""Known-well power-curve diagnosis: references, validation by well, held-out test, model.

Each sample of a generated set was simulated on well ``sample_well(seed, well_id)`` (the
set's seed is in its manifest) in some working state.  This script simulates the NORMAL
cycle of every well once per design-uncertainty level (:data:`rodpump.diagnosis.reference.
UNCERTAINTY`: exact, nominal, large; the uncertain quantities redrawn per well), caches it,
and trains the known-well classifier on ``[measured wattmeter cycle | reference]`` rows
(:mod:`rodpump.diagnosis.reference`, the ``diagnosis.model`` machinery: grouped CV,
abstention, compact export).

Steps (``--steps``, comma-separated):

* ``references``: simulate and cache the references (``--cache DIR``; resumable: a cache
  file per set and level, rewritten every 100 wells);
* ``validate``: on ``--train-dir`` only, split BY WELL (80/20, ``--seed``), fit on 80 %,
  report the held-out 20 % per level (every choice is made here);
* ``test``: fit on all of ``--train-dir`` per level, evaluate ``--test-dir`` once, write
  ``--out/<level>/metrics.json`` + ``confusion.png`` and ``--out/summary.json``;
* ``model``: fit on all of ``--train-dir`` at the ``nominal`` level and export
  ``--model-out`` (the model ``rodpump diagnose predict --source power --well SPEC`` uses).

Run (the figures of docs/diagnosis.md "Known-well diagnosis")::

    nice -n 10 python scripts/diagnosis_known_well.py --train-dir /work/data/final-train \\
        --test-dir /work/data/final-test --cache /tmp/i9k-cache \\
        --steps references,validate,test,model --out docs/diagnosis/known-well \\
        --model-out src/rodpump/diagnosis/models/known_well.json.gz
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from rodpump.diagnosis.reference import UNCERTAINTY, well_reference
from rodpump.errors import ParameterError, SimulationError


def log(s):
    print(f"[{time.strftime('%H:%M:%S')}] {s}", file=sys.stderr, flush=True)


def set_seed(d) -> int:
    man = json.loads((Path(d) / "manifest.json").read_text())
    return int(man["config"]["seed"]), int(man["config"].get("max_cycles", 25))


def base_level(level):
    """``"nominal#2"`` -> ``"nominal"`` (a further independent draw of that level)."""
    return level.split("#")[0]


def draw_seed(seed, well_id, level):
    base, _, k = level.partition("#")
    return int(np.random.SeedSequence([int(seed), int(well_id), 0x4B57,
                                       list(UNCERTAINTY).index(base), int(k or 0)]
                                      ).generate_state(1)[0])


def cache_file(cache, d, level):
    return Path(cache) / f"{Path(d).name}-{level}.npz"


def _save(path, recs):
    ids = sorted(recs)
    tmp = str(path) + ".tmp.npz"
    np.savez(tmp, well_id=np.array(ids, int),
             power=np.array([recs[i]["power"] for i in ids], float).reshape(len(ids), -1),
             spm=np.array([recs[i]["spm"] for i in ids], float),
             submergence=np.array([recs[i]["sub"] for i in ids], float),
             ok=np.array([recs[i]["ok"] for i in ids], bool))
    os.replace(tmp, path)


def _load(path):
    if not Path(path).is_file():
        return {}
    z = np.load(path)
    return {int(w): {"power": z["power"][k], "spm": float(z["spm"][k]),
                     "sub": float(z["submergence"][k]), "ok": bool(z["ok"][k])}
            for k, w in enumerate(z["well_id"])}


def build_references(d, cache, levels, max_wells=None):
    from rodpump.diagnosis.reference import ReferenceCurve
    from rodpump.diagnosis.signals import N_POWER
    from rodpump.states.population import sample_well

    seed, max_cycles = set_seed(d)
    from rodpump.dataset import load

    wells = sorted(set(int(w) for w in load(d, columns=["well_id"])["well_id"]))
    if max_wells:
        wells = wells[:max_wells]
    Path(cache).mkdir(parents=True, exist_ok=True)
    exact = _load(cache_file(cache, d, "exact"))
    for level in ["exact"] + [lv for lv in levels if lv != "exact"]:
        path = cache_file(cache, d, level)
        recs = exact if level == "exact" else _load(path)
        todo = [w for w in wells if w not in recs]
        log(f"{Path(d).name} {level}: {len(todo)} of {len(wells)} references to simulate")
        t0 = time.time()
        for j, w in enumerate(todo):
            well = sample_well(seed, w)
            ex = None
            if level != "exact":
                e = exact.get(w)
                if e is None or not e["ok"]:
                    recs[w] = {"power": np.full(N_POWER, np.nan), "spm": np.nan, "sub": np.nan,
                               "ok": False}
                    continue
                ex = ReferenceCurve(e["power"], e["spm"], well.wellbore.pump_depth_m - e["sub"],
                                    e["sub"], 0)
            try:
                r = well_reference(well, base_level(level), draw_seed(seed, w, level),
                                   max_cycles, ex)
                recs[w] = {"power": r.power_W, "spm": r.spm, "sub": r.submergence_m, "ok": True}
            except (ParameterError, SimulationError) as e:
                log(f"  well {w}: {e}")
                recs[w] = {"power": np.full(N_POWER, np.nan), "spm": np.nan, "sub": np.nan,
                           "ok": False}
            if (j + 1) % 100 == 0:
                _save(path, recs)
                log(f"  {j + 1}/{len(todo)} ({(j + 1) / (time.time() - t0):.1f}/s)")
        _save(path, recs)
        if level == "exact":
            exact = recs


def load_set(d, cache, level, signals="measured", augment=1, seed=0):
    """Measured curves, labels, wells and the reference of each sample (rows whose reference
    failed are dropped, their states returned).  ``augment`` > 1 adds ``augment - 1`` further
    wattmeter realisations of each sample (rodpump.diagnosis.data.remeasure) with the same
    reference (training only)."""
    from rodpump.dataset import load
    from rodpump.diagnosis.data import power_matrix, remeasure

    cols = ["sample_id", "well_id", "state", "meas_power_t_s", "meas_power_W", "t_s", "power_W",
            "severity"]
    if augment > 1:
        cols += ["current_A", "position_m", "load_N", "params"]
    df = load(d, columns=cols)
    M = power_matrix(df, measured=signals == "measured", use_angle=False)
    recs = _load(cache_file(cache, d, level))
    w = df["well_id"].to_numpy().astype(int)
    ok = np.array([recs.get(int(k), {"ok": False})["ok"] for k in w])
    R = np.array([recs[int(k)]["power"] if o else np.zeros(M.shape[1])
                  for k, o in zip(w, ok, strict=True)])
    y = df["state"].to_numpy().astype(str)
    sev = df["severity"].to_numpy()
    aug = np.zeros(len(y), bool)
    if augment > 1:
        extra = []
        for i in np.nonzero(ok)[0]:
            row = df.iloc[int(i)]
            for j in range(1, augment):
                r = remeasure(row, seed * 1_000_003 + int(i) * 64 + j)
                extra.append((int(i), r))
        Me = power_matrix([r for _, r in extra], measured=True)
        ie = np.array([i for i, _ in extra], int)
        M = np.concatenate([M, Me])
        R = np.concatenate([R, R[ie]])
        y = np.concatenate([y, y[ie]])
        w = np.concatenate([w, w[ie]])
        sev = np.concatenate([sev, sev[ie]])
        ok = np.concatenate([ok, ok[ie]])
        aug = np.concatenate([aug, np.ones(len(ie), bool)])
    return M[ok], R[ok], y[ok], w[ok], y[~ok & ~aug], sev[ok], aug[ok]


def train_set(a, lv):
    """The training rows of level ``lv``: each sample with ``--train-draws`` references of
    its well (independent design draws; exact: one) and ``--augment`` wattmeter records.
    Returns ``(M, R, y, w, primary)``, ``primary`` marking each sample's own record with the
    first draw (the rows a validation scores)."""
    draws = 1 if base_level(lv) == "exact" else max(1, a.train_draws)
    parts = []
    for k in range(draws):
        lk = lv if k == 0 else f"{lv}#{k}"
        M, R, y, w, _, _, aug = load_set(a.train_dir, a.cache, lk, a.signals, a.augment)
        parts.append((M, R, y, w, ~aug & (k == 0)))
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(5))


def training_hash(d):
    """SHA-256 of the training set's sample ids, wells and states (diagnosis.model)."""
    from rodpump.dataset import load
    from rodpump.diagnosis.model import manifest_hash

    return manifest_hash(load(d, columns=["sample_id", "well_id", "state"]))


def fit(M, R, y, w, kind, **kw):
    from rodpump.diagnosis.model import fit_model
    from rodpump.diagnosis.reference import known_well_rows

    X = known_well_rows(M, R)
    return fit_model(X, y, w, source="known_well", kind=kind, **kw)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train-dir", required=True)
    ap.add_argument("--test-dir")
    ap.add_argument("--cache", default="/tmp/i9k-cache")
    ap.add_argument("--levels", default="exact,nominal,large")
    ap.add_argument("--steps", default="references,validate")
    ap.add_argument("--kind", default="gbm", help="svm or gbm")
    ap.add_argument("--out", default="docs/diagnosis/known-well")
    ap.add_argument("--model-out")
    ap.add_argument("--model-level", default="nominal")
    ap.add_argument("--seed", type=int, default=9)
    ap.add_argument("--max-wells", type=int)
    ap.add_argument("--signals", default="measured", help="measured (the wattmeter records, "
                    "default) or true (the simulator's curves: the sensor-free ceiling)")
    ap.add_argument("--augment", type=int, default=1, help="wattmeter realisations per "
                    "training sample (default 1: the set's own)")
    ap.add_argument("--max-iter", type=int, default=150, help="gbm boosting iterations")
    ap.add_argument("--train-draws", type=int, default=1, help="reference draws per training "
                    "well for the uncertain levels (LEVEL, LEVEL#1, ...; default 1)")
    ap.add_argument("--groups", help="feature groups (default: all of KNOWN_WELL_GROUPS)")
    ap.add_argument("--train-level", help="validate: train on this level's references, "
                    "validate on each of --levels (default: the same level)")
    a = ap.parse_args(argv)
    levels = [s for s in a.levels.split(",") if s]
    grid = ({"learning_rate": [0.1], "max_iter": [a.max_iter]} if a.kind == "gbm"
            else {"C": [30.0], "gamma": ["scale"]})
    gkw = {"groups": tuple(a.groups.split(","))} if a.groups else {}
    steps = set(a.steps.split(","))
    from rodpump.diagnosis.evaluate import confusion_png, evaluate_model, metrics
    from rodpump.diagnosis.reference import known_well_rows
    from rodpump.io import write_json

    if "references" in steps:
        extra = [f"{lv}#{k}" for lv in levels if base_level(lv) != "exact"
                 for k in range(1, a.train_draws)]
        build_references(a.train_dir, a.cache, levels + extra, a.max_wells)
        if a.test_dir:
            build_references(a.test_dir, a.cache, levels, a.max_wells)
    summary = {}
    if "validate" in steps:
        for lv in levels:
            M, R, y, w, prim = train_set(a, lv)
            rng = np.random.default_rng(a.seed)
            wu = np.unique(w)
            val = set(rng.choice(wu, size=len(wu) // 5, replace=False).tolist())
            iv = np.array([k in val for k in w])
            it = ~iv
            iv &= prim
            if a.train_level and a.train_level != lv:
                M2, R2, y2, w2, _ = train_set(a, a.train_level)
                it2 = ~np.array([k in val for k in w2])
                m = fit(M2[it2], R2[it2], y2[it2], w2[it2], a.kind, min_coverage=0.95,
                        grid=grid, **gkw)
            else:
                m = fit(M[it], R[it], y[it], w[it], a.kind, min_coverage=0.95,
                        grid=grid, **gkw)
            res = evaluate_model(m, known_well_rows(M[iv], R[iv]), y[iv])
            log(f"validate {lv}: macro recall {res['macro_recall']:.3f} accuracy "
                f"{res['accuracy']:.3f} on {res['n']} samples of {len(val)} wells "
                f"(train {int(it.sum())} rows)")
            summary[lv] = {"macro_recall": res["macro_recall"], "accuracy": res["accuracy"],
                           "recall": res["recall"]}
            print(json.dumps({"validate": lv, "macro_recall": res["macro_recall"],
                              "recall": res["recall"]}), flush=True)
    if "test" in steps:
        out = Path(a.out)
        test_sum = {}
        for lv in levels:
            M, R, y, w, _ = train_set(a, lv)
            m = fit(M, R, y, w, a.kind, min_coverage=0.95,
                    grid=grid, **gkw)
            Mt, Rt, yt, wt, ybad, _, _ = load_set(a.test_dir, a.cache, lv, a.signals)
            res = evaluate_model(m, known_well_rows(Mt, Rt), yt)
            # the samples of wells whose normal reference did not settle count as errors
            P = m.predict_proba(known_well_rows(Mt, Rt))
            best = np.asarray(m.classes, dtype=object)[np.argmax(P, axis=1)]
            allm = metrics(np.concatenate([yt, ybad]),
                           np.concatenate([best, np.full(len(ybad), "uncertain")]))
            res.update(level=lv, uncertainty=UNCERTAINTY[base_level(lv)].to_dict(), kind=a.kind,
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
        M, R, y, w, _ = train_set(a, a.model_level)
        m = fit(M, R, y, w, a.kind, min_coverage=0.95,
                grid=grid, **gkw,
                manifest={"training_set": str(a.train_dir),
                          "training_manifest_sha256": training_hash(a.train_dir),
                          "training_physics_hash": json.loads(
                              (Path(a.train_dir) / "manifest.json").read_text())["physics_hash"],
                          "design_uncertainty": UNCERTAINTY[a.model_level].to_dict(),
                          "references": "normal cycle of each training well, one draw of "
                                        f"the {a.model_level} design uncertainty"})
        m.export(a.model_out)
        log(f"wrote {a.model_out} ({Path(a.model_out).stat().st_size / 1e6:.2f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
