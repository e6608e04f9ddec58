"""Benchmark of the known-well diagnosis (rodpump.diagnosis.reference): prints figures, no
assertions.

    PYTHONPATH=src python bench/bench_known_well.py [--n 4000] [--wells 20]

* reference: seconds per normal-cycle simulation of ``--wells`` population wells (seed 9;
  done once per well and design);
* diagnosis: curves per second for the known-well features plus the built-in known-well
  model (numpy runtime, one thread, batch of ``--n`` measured-like curves of one well),
  beside the well-blind power features + the built-in power model on the same curves in the
  same process (the baseline), and their ratio.

The machine probe of shared/tools/machine_probe.py is printed beside the figures.
"""

from __future__ import annotations

import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from _probe import machine_probe as probe  # noqa: E402  (bench/ is on sys.path)

from rodpump.cli import int_in, run_script, script_parser


def main(argv=None) -> int:
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int_in(1, 10_000_000), default=4000)
    ap.add_argument("--wells", type=int_in(1, 100000), default=20)
    a = ap.parse_args(argv)
    from rodpump.diagnosis.api import builtin_model
    from rodpump.diagnosis.reference import (
        known_well_rows,
        load_known_well_model,
        simulate_reference,
    )
    from rodpump.states.population import sample_well

    simulate_reference(sample_well(9, 0), max_cycles=25)    # kernel loaded / compiled
    t = []
    ref = None
    for k in range(1, a.wells + 1):
        t0 = time.perf_counter()
        r = simulate_reference(sample_well(9, k), max_cycles=25)
        t.append(time.perf_counter() - t0)
        ref = ref if ref is not None else r
    print(f"reference simulation: median {np.median(t) * 1e3:.0f} ms, max {max(t) * 1e3:.0f} "
          f"ms per well ({a.wells} population wells)")
    rng = np.random.default_rng(0)
    R = ref.power_W
    M = (R[None, :] * (1 + 0.02 * rng.standard_normal((a.n, 1)))
         + 0.01 * np.ptp(R) * rng.standard_normal((a.n, R.size)))
    M = np.stack([np.roll(m, int(s)) for m, s in zip(M, rng.integers(0, R.size, a.n),
                                                      strict=True)])
    kw = load_known_well_model()
    blind = builtin_model("power")
    out = {}
    for name, f in (("well-blind power model (baseline)", lambda: blind.predict_proba_rows(M)),
                    ("known-well features + model", lambda: kw.predict_proba_rows(
                        known_well_rows(M, R)))):
        f()
        best = min(_timed(f) for _ in range(3))
        out[name] = a.n / best
        print(f"{name}: {a.n / best:,.0f} curves/s (best of 3, one thread, batch {a.n})")
    k = list(out)
    print(f"ratio known-well / well-blind: {out[k[1]] / out[k[0]]:.2f}")
    p = probe()
    print(f"machine probe: {p:.0f}x real time" if p else "machine probe: not available")
    return 0


def _timed(f):
    t0 = time.perf_counter()
    f()
    return time.perf_counter() - t0


if __name__ == "__main__":
    sys.exit(run_script(main))
