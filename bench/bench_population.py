"""Benchmark of the population sampler (prints figures; no assertions).

    .venv/bin/python bench/bench_population.py [--wells 30]

Prints the time per ``sample_well`` and per ``balance_counterweight`` call against the
baseline in the same process: the previous balance (a bounded scalar search that
re-evaluated the whole quasi-static torque curve, 180 Numba calls, at every trial mass,
~17 times per well), and the figure of /work/shared/tools/machine_probe.py.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time

import numpy as np
from _probe import machine_probe as _probe  # noqa: E402  (bench/ is on sys.path)

from rodpump.cli import int_in, run_script, script_parser
from rodpump.states.population import (
    G,
    _quasi_static_torque,
    balance_counterweight,
    sample_well,
)


def balance_baseline(geom, masses, F_up, F_dn, m_rod, w_cr):
    """The previous implementation (torque curve re-evaluated at every trial mass)."""
    from scipy.optimize import minimize_scalar

    def peak(m):
        return float(np.abs(_quasi_static_torque(
            geom, dataclasses.replace(masses, counterweight_mass_kg=m), F_up, F_dn, m_rod,
            w_cr)).max())

    hi = 2.0 * (F_up + F_dn) * geom.stroke_m / (2 * masses.counterweight_radius_m * G) + 1000
    r = minimize_scalar(peak, bounds=(0.0, hi), method="bounded", options={"xatol": 1.0})
    return float(r.x), peak(float(r.x))


def main(argv=None):
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--wells", type=int_in(1, 100000), default=30)
    a = ap.parse_args(argv)
    sample_well(0, 0)  # compile / load caches
    t = time.perf_counter()
    wells = [sample_well(1, i) for i in range(a.wells)]
    t_well = (time.perf_counter() - t) / a.wells
    cases = [(w.geometry, dataclasses.replace(w.masses, counterweight_mass_kg=0.0),
              6e4, 2.5e4, 3000.0, 2 * np.pi * 6 / 60) for w in wells]
    t = time.perf_counter()
    new = [balance_counterweight(*c) for c in cases]
    t_new = (time.perf_counter() - t) / len(cases)
    t = time.perf_counter()
    old = [balance_baseline(*c) for c in cases]
    t_old = (time.perf_counter() - t) / len(cases)
    dm = max(abs(x[0] - y[0]) for x, y in zip(new, old, strict=True))
    dpk = max(abs(x[1] - y[1]) / y[1] for x, y in zip(new, old, strict=True))
    print(f"sample_well: {t_well * 1e3:.1f} ms per well ({a.wells} wells)")
    print(f"balance_counterweight: {t_new * 1e3:.2f} ms, baseline {t_old * 1e3:.2f} ms, "
          f"ratio {t_old / t_new:.1f}x; largest difference {dm:.2f} kg, peak {dpk:.2e}")
    print(f"load average {os.getloadavg()[0]:.2f}; machine_probe {_probe()}")
    return 0


if __name__ == "__main__":
    sys.exit(run_script(main))
