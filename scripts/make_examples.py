"""Rebuild the example inputs of the README: examples/card.csv and examples/well.dyn, the
dynamometer card of examples/my-well.toml as a field dynamometer would record it.

    PYTHONPATH=src python scripts/make_examples.py [--out examples] [--seed 3]

Steps: simulate ``examples/my-well.toml`` (merged over seed-default) to its periodic steady
state; take the last cycle's surface card; pass it through the field measurement model
(:func:`rodpump.states.measurement.measure_card`: load-cell gain, offset, noise,
quantization and bandwidth, position sensor, seeded) and write it

* ``card.csv``: a headed CSV ``position,load`` in inches and pounds, without units in the
  header (``rodpump analyze card.csv --position-unit in --load-unit lb --spm ...``);
* ``well.dyn``: the Theta-style ``.DYN`` text subset of :mod:`rodpump.analysis.card`
  (``WELL``, ``SPM``, ``STROKE``, ``UNITS = field``, ``POINTS`` headers, then
  ``position load`` pairs in in and lb);
* ``power.csv``: the motor's active power over the last cycle through the wattmeter model
  (:func:`rodpump.states.measurement.measure_power`), ``t_s,power_kW``, and ``power.txt``,
  the same values only (kW, one a line, sampled at 50 Hz: ``--sample-rate 50``);
* ``cards/``: the same well's measured card in three working states (``normal.csv``,
  ``fluid_pound.csv``, ``gas_interference.csv``; ``rodpump simulate --state NAME:0.6``),
  a folder of field exports for ``rodpump diagnose predict examples/cards/``.

``examples/my-well.toml`` itself is written by hand (it is the input).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from rodpump.cli import int_in, run_script, script_parser

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "examples"))
    ap.add_argument("--seed", type=int_in(0, 2**32 - 1), default=3)
    ap.add_argument("--points", type=int_in(16, 4096), default=144)
    a = ap.parse_args(argv)
    from rodpump.config import resolve_params
    from rodpump.io import atomic_write_text, make_output_folder
    from rodpump.simulator.simulation import simulate
    from rodpump.states.measurement import measure_card
    from rodpump.units import to_field

    out = make_output_folder(a.out, "--out")  # before the simulation, not after it
    p = resolve_params(None, str(ROOT / "examples" / "my-well.toml"), [])
    r = simulate(p)
    c = r.last_cycle
    t = c["t_s"] - c["t_s"][0]
    m = measure_card(c["polished_rod_position_m"], c["polished_rod_load_N"], t, seed=a.seed)
    k = np.linspace(0, m.t_s.size, a.points, endpoint=False).astype(int)
    x_in = np.asarray(to_field(m.position_m[k], "in"), dtype=float)
    F_lb = np.asarray(to_field(m.load_N[k], "lb"), dtype=float)
    spm = r.summary.spm
    stroke_in = float(to_field(r.summary.stroke_m, "in"))
    rows = "\n".join(f"{x:.3f},{f:.1f}" for x, f in zip(x_in, F_lb, strict=True))
    atomic_write_text(out / "card.csv", "position,load\n" + rows + "\n")
    head = [f"; surface card of examples/my-well.toml, simulated by rodpump and measured "
            f"with the field sensor model (seed {a.seed}); scripts/make_examples.py",
            "WELL = my-well", f"SPM = {spm:.2f}",
            f"STROKE = {stroke_in:.1f}", "UNITS = field",
            f"POINTS = {a.points}"]
    pairs = "\n".join(f"{x:8.3f} {f:9.1f}" for x, f in zip(x_in, F_lb, strict=True))
    atomic_write_text(out / "well.dyn", "\n".join(head) + "\n" + pairs + "\n")
    from rodpump.states.measurement import measure_power

    mp = measure_power(t, c["motor_active_power_W"], seed=a.seed)
    atomic_write_text(out / "power.csv", "t_s,power_kW\n" + "\n".join(
        f"{ti:.3f},{pi / 1e3:.3f}" for ti, pi in zip(mp.t_s, mp.power_W, strict=True)) + "\n")
    rate = 1.0 / float(np.median(np.diff(mp.t_s)))
    if abs(rate - 50.0) > 1e-6:
        raise SystemExit(f"the wattmeter of seed {a.seed} samples at {rate:g} Hz; the docs say "
                         "--sample-rate 50 for examples/power.txt: choose another --seed")
    atomic_write_text(out / "power.txt", "\n".join(f"{pi / 1e3:.3f}" for pi in mp.power_W)
                      + "\n")
    from rodpump.states import apply_states

    for k_state, name in enumerate(("normal", "fluid_pound", "gas_interference")):
        q = p if name == "normal" else apply_states(p, f"{name}:0.6")
        cs = simulate(q).last_cycle
        ts = cs["t_s"] - cs["t_s"][0]
        ms = measure_card(cs["polished_rod_position_m"], cs["polished_rod_load_N"], ts,
                          seed=a.seed + 1 + k_state)
        ks = np.linspace(0, ms.t_s.size, a.points, endpoint=False).astype(int)
        atomic_write_text(out / "cards" / f"{name}.csv", "position_in,load_lb\n" + "\n".join(
            f"{float(to_field(x, 'in')):.3f},{float(to_field(f, 'lb')):.1f}"
            for x, f in zip(ms.position_m[ks], ms.load_N[ks], strict=True)) + "\n")
    print(f"my-well: SPM {spm:.2f}, stroke {stroke_in:.1f} in, "
          f"{a.points} points; wrote card.csv, well.dyn, power.csv, cards/*.csv in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(run_script(main))
