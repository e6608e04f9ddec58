"""Field-file layouts do not change the diagnosis: the measured cards and power curves of a
labelled set (``rodpump dataset generate``: the sensor-model records) are written in the
layouts field systems export (field units with a header, headerless, semicolon with
decimal commas and metadata lines, several strokes started mid-stroke, JSON, .xlsx,
ISO date-times, sample numbers with a rate, per-phase powers ...), read back by
``rodpump.measured`` and diagnosed with the built-in models; each layout's answers are
compared with the answers on the in-memory arrays, and scored against the labels.

    rodpump dataset generate --n 1000 --seed 10 --out /tmp/rodpump-builtin/test
    python docs/studies/measured_layouts.py --data /tmp/rodpump-builtin/test --n 120 [--out DIR]

Prints one row per layout: files read, answers identical to the arrays', accuracy on the
states the model knows; writes ``measured_layouts.json`` to ``--out`` when given.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

IN, LB = 0.0254, 4.4482216152605


def _rows(cols, delim=",", dec=False, nd=6):
    out = []
    for r in zip(*cols, strict=True):
        cells = [c if isinstance(c, str) else
                 (f"{c:.{nd}f}".replace(".", ",") if dec else f"{c:.{nd}f}") for c in r]
        out.append(delim.join(cells))
    return "\n".join(out) + "\n"


def card_layouts(x, F, period_s=None):
    """name -> (file suffix, writer(path)); with ``period_s`` [s] also a card with a time
    column whose position axis is upside down (read back flipped: rodpump.measured.axis)."""
    n = len(x)

    def multi(p):
        k = int(0.37 * n)
        xs = np.r_[x[k:], x, x, x[:k + n // 2]]
        Fs = np.r_[F[k:], F, F, F[:k + n // 2]]
        p.write_text("Position (in),Load (lb)\n" + _rows([xs / IN, Fs / LB]))

    def xlsx(p):
        import openpyxl

        wb = openpyxl.Workbook()
        ws = wb.active
        ws.append(["Well:", "test"])
        ws.append(["Position (ft)", "Load (kN)"])
        for a, b in zip(x / 0.3048, F / 1e3, strict=True):
            ws.append([float(a), float(b)])
        wb.save(p)

    return {
        "csv in/lb header": (".csv", lambda p: p.write_text(
            "Position (in),Load (lbs)\n" + _rows([x / IN, F / LB]))),
        "headerless in/lb (guessed)": (".txt", lambda p: p.write_text(
            _rows([x / IN, F / LB], delim="  "))),
        "semicolon m/kN decimal comma + metadata": (".csv", lambda p: p.write_text(
            "Well: X\nSPM: 8,0\nDisplacement [m];Force [kN]\n"
            + _rows([x, F / 1e3], delim=";", dec=True, nd=7))),
        "tab POS_IN/LOAD_KLB reversed": (".tsv", lambda p: p.write_text(
            "POS_IN\tLOAD_KLB\n" + _rows([x[::-1] / IN, F[::-1] / LB / 1e3], delim="\t",
                                         nd=7))),
        "2.5 strokes from mid-stroke": (".csv", multi),
        "units row + text columns": (".csv", lambda p: p.write_text(
            "Well,Date,Position,Load\n,,in,lb\n" + _rows([["A-1"] * n, ["2024-03-01"] * n,
                                                         x / IN, F / LB]))),
        "json mm/kgf": (".json", lambda p: p.write_text(json.dumps(
            {"units": {"position": "mm", "load": "kgf"}, "card": {
                "position": list(x * 1e3), "load": list(F / 9.80665)}}))),
        "xlsx ft/kN": (".xlsx", xlsx),
        **({"time + upside-down position in/lb": (".csv", lambda p: p.write_text(
            "Time (s),Position (in),Load (lb)\n" + _rows(
                [np.arange(n) * period_s / n, (np.nanmax(x) - x) / IN, F / LB])))}
           if period_s else {}),
    }


def power_layouts(t, P):
    t = t - t[0]
    t0 = dt.datetime(2024, 3, 1, 23, 59, 0)
    dtt = float(np.median(np.diff(t)))

    def xlsx(p):
        import openpyxl

        wb = openpyxl.Workbook()
        ws = wb.active
        ws.append(["Date/Time", "Power (kW)"])
        for a, b in zip(t, P / 1e3, strict=True):
            ws.append([t0 + dt.timedelta(seconds=float(a)), float(b)])
        wb.save(p)

    return {
        "csv s/kW header": (".csv", lambda p: p.write_text(
            "Time (s),Power (kW)\n" + _rows([t, P / 1e3]))),
        "headerless ms/kW (guessed)": (".txt", lambda p: p.write_text(
            _rows([t * 1e3, P / 1e3], delim="\t"))),
        "ISO date-times, W": (".csv", lambda p: p.write_text("Timestamp,Active Power (W)\n" + _rows(
            [[(t0 + dt.timedelta(seconds=float(a))).isoformat(timespec="milliseconds")
              for a in t], P], nd=2))),
        "sample number + rate line": (".csv", lambda p: p.write_text(
            f"Sample rate: {1 / dtt:.9g} Hz\nSample;P (kW)\n"
            + _rows([[str(i) for i in range(len(t))], P / 1e3], delim=";", dec=True))),
        "3 phases, European date-times": (".csv", lambda p: p.write_text(
            "Timestamp;P_L1 (kW);P_L2 (kW);P_L3 (kW)\n" + _rows(
                [[(t0 + dt.timedelta(seconds=float(a))).strftime("%d.%m.%Y %H:%M:%S,%f")[:-3]
                  for a in t], 0.3 * P / 1e3, 0.33 * P / 1e3, 0.37 * P / 1e3], delim=";",
                dec=True, nd=4))),
        "json records hp": (".json", lambda p: p.write_text(json.dumps(
            [{"t_s": float(a), "power_hp": float(b) / 745.69987158227}
             for a, b in zip(t, P, strict=True)]))),
        "xlsx date-times kW": (".xlsx", xlsx),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", required=True, help="a labelled set (rodpump dataset generate)")
    ap.add_argument("--n", type=int, default=120, help="samples (default 120)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", help="folder for measured_layouts.json")
    a = ap.parse_args(argv)

    from rodpump.dataset import load
    from rodpump.diagnosis.api import builtin_model, diagnose_rows, prepare
    from rodpump.diagnosis.data import read_measurement
    from rodpump.errors import ParameterError
    from rodpump.measured.axis import FLIP_BELOW, work_ratio

    df = load(a.data)
    rng = np.random.default_rng(a.seed)
    idx = rng.choice(len(df), size=min(a.n, len(df)), replace=False)
    models = {s: builtin_model(s) for s in ("card", "power")}
    res: dict = {}
    ratios: list = []             # the cards' work ratio in time order (rodpump.measured.axis)
    t_start = time.time()
    with tempfile.TemporaryDirectory(prefix="rodpump-layouts-") as tmp:
        tmp = Path(tmp)
        for i in idx:
            r = df.iloc[int(i)]
            state = str(r["state"])
            for src in ("card", "power"):
                m = models[src]
                if src == "card":
                    x = np.asarray(r["meas_position_m"], float)
                    F = np.asarray(r["meas_load_N"], float)
                    ref_rec = {"position_m": x, "load_N": F}
                    period = 60.0 / float(r["spm"]) if np.isfinite(r["spm"]) else None
                    lays = card_layouts(x, F, period)
                    ratios.append(work_ratio(x, F))
                else:
                    t = np.asarray(r["meas_power_t_s"], float)
                    P = np.asarray(r["meas_power_W"], float)
                    ref_rec = {"t_s": t, "power_W": P}
                    lays = power_layouts(t, P)
                try:
                    ref = diagnose_rows(m, prepare(src, **ref_rec))[0]
                except ParameterError:
                    continue       # a record the model's checks refuse as arrays too
                for name, (suf, write) in lays.items():
                    e = res.setdefault(f"{src}: {name}", {"n": 0, "read": 0, "same": 0,
                                                          "known": 0, "correct": 0,
                                                          "errors": []})
                    e["n"] += 1
                    f = tmp / f"s{i}{suf}"
                    write(f)
                    try:
                        rec = read_measurement(f)
                        X = prepare(src, **{k: v for k, v in rec.items()
                                            if k not in ("kind", "meta")})
                        d = diagnose_rows(m, X)[0]
                    except ParameterError as err:
                        if len(e["errors"]) < 3:
                            e["errors"].append(str(err).replace(str(f), f.name))
                        continue
                    e["read"] += 1
                    e["same"] += int(d.best_state == ref.best_state)
                    if state in m.classes:
                        e["known"] += 1
                        e["correct"] += int(d.state == state)
    print(f"{'layout':48s} {'read':>9s} {'same answer':>12s} {'accuracy':>9s}")
    for k, e in res.items():
        acc = e["correct"] / e["known"] if e["known"] else float("nan")
        print(f"{k:48s} {e['read']:4d}/{e['n']:<4d} {e['same'] / max(e['read'], 1):12.3f} "
              f"{acc:9.3f}")
        for er in e["errors"]:
            print(f"    refused: {er}")
    rr = np.asarray(ratios)
    axis = {"min": float(np.nanmin(rr)), "p1": float(np.nanpercentile(rr, 1)),
            "below_0": int(np.sum(rr < 0)), "flipped_wrongly": int(np.sum(rr < -FLIP_BELOW)),
            "recognised_if_flipped": float(np.mean(rr > FLIP_BELOW)), "n": int(rr.size)}
    print(f"card work ratio in time order (axis check, flip below -{FLIP_BELOW:g}): min "
          f"{axis['min']:.3f}, 1st percentile {axis['p1']:.3f}, {axis['below_0']} below 0, "
          f"{axis['flipped_wrongly']} of {axis['n']} would be flipped wrongly; a flipped card "
          f"is recognised in {axis['recognised_if_flipped']:.1%}")
    print(f"({len(idx)} samples of {a.data}, {time.time() - t_start:.0f} s)")
    if a.out:
        from rodpump.io import write_json

        Path(a.out).mkdir(parents=True, exist_ok=True)
        write_json(Path(a.out) / "measured_layouts.json",
                   {"data": str(a.data), "n_samples": int(len(idx)), "layouts": res,
                    "card_work_ratio": axis})
    return 0


if __name__ == "__main__":
    sys.exit(main())
