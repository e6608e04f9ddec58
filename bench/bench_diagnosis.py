"""Benchmark of the diagnosis: curves per second for feature extraction plus prediction on
one core, and training time (prints figures; no assertions).

    PYTHONPATH=src python bench/bench_diagnosis.py [--n 20000] [--train 10000]
        [--models M.json.gz ...]

Power curves and cards come from seed-default simulated in four states, recorded with
noise and random start points.  Figures (one thread, batch of ``--n``):

* power: features (valve points, (2.1)-(2.8), extensions) alone, then + the built-in
  model through the numpy runtime, and the same model through a per-curve Python loop
  (the baseline, same process: what a naive "one curve at a time" service does); with
  ``--models`` further model files the same way (e.g. the SVM baseline beside the CNN);
* card: the same for the card model (normalisation and resampling per card included);
* training: fit of the SVM and of the gradient boosting on ``--train`` records (one fit,
  fixed hyperparameters): of a generated set with ``--data DIR`` (its field records plus
  further sensor realisations, all its states), else seed-default power curves; and, when
  PyTorch is installed, two epochs of the power CNN (seconds per epoch).

The machine probe of shared/tools/machine_probe.py is printed beside the figures.
"""

from __future__ import annotations

import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from _probe import machine_probe as probe  # noqa: E402  (bench/ is on sys.path)

from rodpump.cli import int_in, run_script, script_parser
from rodpump.diagnosis import data as D  # noqa: E402
from rodpump.diagnosis.api import builtin_model  # noqa: E402
from rodpump.diagnosis.data import card_matrix, power_matrix  # noqa: E402
from rodpump.diagnosis.features import power_features  # noqa: E402


def _record(row, rng, m, noise=0.01):
    """A record of the true cycle of ``row``: ``m`` samples from a random start, white noise
    of ``noise`` x the range on power, position and load."""
    t = np.asarray(row["t_s"], float)
    T = t[-1] + (t[-1] - t[-2])
    tq = (np.arange(m) * T / m + rng.uniform(0, T)) % T
    out = {"t_s": np.arange(m) * T / m}
    for k in ("power_W", "position_m", "load_N"):
        y = np.asarray(row[k], float)
        yi = np.interp(tq, np.concatenate([t, [T]]), np.concatenate([y, y[:1]]))
        out[k] = yi + rng.normal(0, noise * np.ptp(y), m)
    return out


def main(argv=None):
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int_in(1, 10_000_000), default=20000)
    ap.add_argument("--train", type=int_in(10, 10_000_000), default=10000)
    ap.add_argument("--data", help="a generated set: training time on its records (default: "
                    "seed-default curves)")
    ap.add_argument("--models", nargs="*", default=[], help="further model files to time")
    a = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    from rodpump.states.extra_wells import preset_sample

    base = [preset_sample("seed-default", st) for st in
            ("normal", "gas_interference", "travelling_valve_leak", "fluid_pound")]
    raw = [_record(base[i % 4], rng, int(rng.integers(100, 250))) for i in range(2000)]
    P0 = power_matrix(raw, use_angle=False)
    C0 = card_matrix(raw[:2000])
    reps = int(np.ceil(a.n / P0.shape[0]))
    P = np.tile(P0, (reps, 1))[:a.n] * (1 + 0.01 * rng.normal(size=(a.n, 1)))
    C = np.tile(C0, (reps, 1))[:a.n]
    print(f"rodpump diagnosis benchmark: {a.n} curves, one thread, python "
          f"{sys.version.split()[0]}")
    t = time.perf_counter()
    power_features(P)
    tf = time.perf_counter() - t
    print(f"power features only            {a.n / tf:10.0f} curves/s")
    from rodpump.diagnosis.runtime import CompactModel

    todo = [("power", P, None), ("card", C, None)]
    for f in a.models:
        mm = CompactModel.load(f)
        todo.append((mm.source, P if mm.source == "power" else C, mm))
    for src, X, m in todo:
        if m is None:
            try:
                m = builtin_model(src)
            except Exception as e:  # noqa: BLE001
                print(f"{src}: no built-in model ({e})")
                continue
        m.predict_proba(X[:50])
        t = time.perf_counter()
        m.predict_proba(X)
        tb = time.perf_counter() - t
        k = min(500, X.shape[0])
        t = time.perf_counter()
        for i in range(k):
            m.predict_proba(X[i:i + 1])
        tl = (time.perf_counter() - t) / k
        print(f"{src:5s} features + {m.kind} prediction (batch) {a.n / tb:10.0f} curves/s   "
              f"per-curve loop {1 / tl:8.0f} curves/s   ratio {tl * a.n / tb:6.1f}x")
    # end to end from raw records (resampling / card normalisation included)
    k = 1000
    t = time.perf_counter()
    power_matrix(raw[:k], use_angle=False)
    tp = time.perf_counter() - t
    t = time.perf_counter()
    card_matrix(raw[:k])
    tc = time.perf_counter() - t
    print(f"raw record -> model input: power {k / tp:8.0f}/s, card {k / tc:8.0f}/s")
    # training time
    from rodpump.diagnosis.model import _one_thread, _pipeline, default_groups

    n = a.train
    if a.data:
        # a generated set (all its states), its field records plus further sensor
        # realisations up to n records: what `rodpump diagnose train` fits
        from rodpump.dataset import load

        df = load(a.data)
        k = max(1, int(np.ceil(n / len(df))))
        from rodpump.diagnosis.training import inputs_checked as _inputs_checked

        recs = D.augmented(df, k, seed=1)[:n]
        Xt = {}
        for src in ("power", "card"):
            X, yy, _, _ = _inputs_checked(recs, src)
            Xt[src] = (X, yy.astype(str))
        what = f"records of {a.data} (all its states)"
    else:
        y = np.asarray([base[i % 4]["state"] for i in range(n)])
        Xp = np.tile(P0, (int(np.ceil(n / P0.shape[0])), 1))[:n]
        Xt = {"power": (Xp * (1 + 0.05 * rng.normal(size=Xp.shape)), y)}
        what = "seed-default power curves (4 states)"
    for src, (X, y) in Xt.items():
        for kind in ("svm", "gbm"):
            pipe = _pipeline(src, kind, default_groups(src))
            with _one_thread():
                t = time.perf_counter()
                pipe.fit(X, y)
                print(f"training {kind} ({src}) on {len(y)} {what}: "
                      f"{time.perf_counter() - t:7.1f} s (one fit, fixed hyperparameters; "
                      f"`diagnose train` makes 5: 4 folds by well + the final fit)")
    try:
        import torch  # noqa: F401

        from rodpump.diagnosis.cnn_train import fit_cnn
    except ImportError:
        print("training cnn: PyTorch not installed")
    else:
        X, y = Xt["power"]
        r = fit_cnn(X, y, np.arange(len(y)) // 4, epochs=2,
                    features=lambda A: power_features(A)[0])
        print(f"training cnn (power) on {len(y)} {what}: {r['fit_time_s'] / 2:7.1f} s per "
              "epoch (incl. augmentation and features; `diagnose train` runs 40)")
    pr = probe()
    print(f"machine probe: {pr:.0f}x real time" if pr else "machine probe: not found")


if __name__ == "__main__":
    sys.exit(run_script(main))
