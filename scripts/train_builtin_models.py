"""Rebuild the built-in diagnosis models (src/rodpump/diagnosis/models/) end to end with the CLI.

    PYTHONPATH=src nice -n 10 python scripts/train_builtin_models.py [--n-train 5000]
        [--n-test 1000] [--seed 9] [--workdir /tmp/rodpump-builtin] [--workers 2]
        [--power-kind cnn] [--power-merge pump] [--kind svm] [--augment-power 3]
        [--augment-card 3] [--epochs 40] [--train-dir DIR --test-dir DIR] [--skip STEPS]
        [--power-wide-units 0]

The shipped files are made by exactly these commands (printed as they run), so anyone can
rebuild them and nobody edits them by hand:

1. ``rodpump dataset generate --n N_TRAIN --out WORK/train --seed SEED`` -- the training set:
   every state of ``rodpump.states.list_states()`` drawn uniformly, on the random well
   population of :func:`rodpump.states.population.sample_well` (4 samples a well), with the
   field measurement model on (rodpump.states.measurement: load-cell noise, gain, offset,
   quantization and bandwidth, 100-250 card samples, ideal / inclinometer / crank-switch
   position; wattmeter rate, averaging filter, gain, noise, quantization);
2. ``rodpump dataset generate --n N_TEST --out WORK/test --seed SEED+1`` -- the held-out set:
   another seed, so other wells (depths, strings, units, SPM, fluids, motors) that training
   never sees;
3. ``rodpump diagnose train --data WORK/train --source power --kind cnn --augment 3
   --epochs 40 --min-coverage 0.95`` -> ``power-all.json.gz``: the power CNN over all 18
   states (``--model builtin:power-all``);
4. the same with ``--merge-states pump`` -> WORK/power-nine.json.gz: a CNN answering the
   nine common pump states, trained on the samples of all states labelled with the common
   state the pump is in (``rodpump.diagnosis.model.PUMP_STATE_OF``: tubing leak,
   unanchored tubing and over/under-counterbalance -> normal, worn pump -> travelling-valve
   leak, gas lock -> gas interference; heavy oil, sticking plunger and flowing well left
   out; ``--power-merge none``: the nine states' own samples, ``--states <nine>``), then
   ``rodpump diagnose combine --models WORK/power-nine.json.gz,power-all.json.gz
   --merge-states pump`` -> ``power.json.gz``, THE DEFAULT power model: the mean of the two
   CNNs' probabilities over the nine common states (the 18-state one's summed by the same
   mapping), the nine-state CNN's abstention threshold.  Both CNNs are trained with PyTorch
   (the ``cnn`` extra) and shipped as numpy weights.  These choices (nine-state CNN,
   18-state CNN summed, their mean) were made on a split BY WELL of the training set
   (docs/studies/training_choices.md), never on the held-out set of step 2.  ``--power-wide-units N``
   (default 0: OFF, the shipped models have none) trains both power CNNs also on
   ``--extra-data WORK/wide-41-N.parquet``: N wells on pumping units of OTHER PROPORTIONS (A/C
   0.80-1.80, P/C 1.00-1.55; the frozen population's units have A/C 1.22-1.45) that
   ``scripts/diagnosis_wide_units.py --out WORK/wide-41-N.parquet --wells N --seed 41``
   simulates first.  Tried with N = 450 (docs/studies/wide_units.md): held-out wide-unit
   wells (seed 42) 0.704 -> 0.768, but the held-out set of
   step 2 0.799 -> 0.776 and seed-default's normal curve still hitting top: not shipped.
   The seed's SVM baseline
   ``--kind svm --augment 3`` (all 18 states) is trained last (WORK/power-svm.json.gz,
   evaluated, not shipped; ``--power-kind svm`` ships SVMs instead of CNNs);
5. ``--source card --states <the nine common states> --min-coverage 0.98
   --extra-data WORK/fast-31.parquet``: the card model (at 0.95 its abstention threshold, 0.44,
   left seed-default's normal card "uncertain"; at 0.98 it is 0.35), trained also on the
   near-resonant wells (N/N_0 0.3-0.5, which the default population hardly draws: 3 of
   2000 final-train wells above 0.30) that ``scripts/diagnosis_fast_wells.py --out
   WORK/fast-31.parquet --wells 200 --seed 31`` simulates first (``--card-fast-wells 0``: none;
   chosen on a split by well of final-train plus another fast set, seed 32: held-out fast
   wells 0.249 -> 0.560, held-out final-train wells 0.843 -> 0.840), and on the slow,
   well-damped wells (N/N_0 0.03-0.12, Gibbs damping 0.3-0.8: the clean, hardly ringing
   cards of slow shallow wells, which the population hardly draws) of
   ``scripts/diagnosis_slow_wells.py --out WORK/slow-41-150.parquet --wells 150 --seed 41``
   (``--card-slow-wells 0``: none; both sets in one Parquet file WORK/card-extra-*.parquet, as
   ``--extra-data`` takes one file; the choice: docs/studies/training_choices.md);
   Then the same card training with ``--states`` the nine plus ``tubing_leak,heavy_oil,
   flowing_well`` -> ``card-12.json.gz`` (``--model builtin:card-12``: the twelve states
   real field records are labelled with; the nine-state ``card.json.gz`` stays the default);
6. ``rodpump diagnose evaluate --data WORK/test`` of the models -> docs/diagnosis/heldout-*/
   (metrics.json, confusion.png): ``heldout-power`` (the default, on the nine states'
   samples), ``heldout-power-all`` (all 18 states), ``heldout-power-all-common`` (the
   18-state model on the nine states' samples), ``heldout-card``, ``heldout-card-12``;
7. the studies docs/studies/presets.py (the presets, normal and faulty, through the new
   models) and docs/studies/robustness.py (the held-out set degraded) -> docs/studies/;
8. last, the SVM baseline of step 4 trained and evaluated (docs/diagnosis/heldout-power-svm/).

Generation resumes: rerunning the script after an interruption continues where it
stopped (same seed, same n).  Runs under ``nice`` are recommended on a shared machine.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

from rodpump.cli import float_in, int_in, run_script, script_parser

ROOT = Path(__file__).resolve().parents[1]
NAMES = ["heldout-power", "heldout-power-all", "heldout-power-all-common", "heldout-card",
         "heldout-card-12", "heldout-power-svm"]
COMMON = ("normal,gas_interference,fluid_pound,travelling_valve_leak,standing_valve_leak,"
          "double_valve_leak,hitting_top,hitting_bottom,rod_parting")
#: the twelve states of ``builtin:card-12``: the nine and the three other states real field
#: records label (tubing leak, heavy / viscous oil, flowing well)
TWELVE = COMMON + ",tubing_leak,heavy_oil,flowing_well"


def run(args):
    cmd = [sys.executable, "-m", "rodpump.cli", *map(str, args)]
    print(time.strftime("%H:%M:%S"), "$ rodpump", " ".join(map(str, args)), file=sys.stderr,
          flush=True)
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
    r = subprocess.run(cmd, env=env)
    if r.returncode:
        sys.exit(f"step failed (exit {r.returncode}): rodpump {' '.join(map(str, args))}")


def main():
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-train", type=int_in(1, 10_000_000), default=5000, help="samples of the training set")
    ap.add_argument("--n-test", type=int_in(1, 10_000_000), default=1000, help="samples of the held-out set")
    ap.add_argument("--seed", type=int_in(0, 2**32 - 2), default=9, help="seed of the training set (the "
                    "held-out set uses seed + 1)")
    ap.add_argument("--per-well", type=int_in(1, 1000), default=4)
    ap.add_argument("--augment-power", type=int_in(1, 20), default=3, help="field measurements per "
                    "sample for the power models")
    ap.add_argument("--power-kind", default="cnn", help="the shipped power model: cnn "
                    "(default; needs PyTorch to train) or svm; the other one (svm or none) is "
                    "trained as the baseline")
    ap.add_argument("--power-merge", default="pump", help="the default (nine-state) power "
                    "model's training labels: pump (--merge-states pump: every state's samples "
                    "as the common state the pump is in; default) or none (the nine states' "
                    "own samples)")
    ap.add_argument("--epochs", type=int_in(2, 500), default=40, help="CNN training epochs")
    ap.add_argument("--no-baseline", action="store_true", help="skip the SVM baseline")
    ap.add_argument("--augment-card", type=int_in(1, 20), default=3, help="field measurements per "
                    "sample for the card model")
    ap.add_argument("--min-coverage", type=float_in(0, 1), default=0.95,
                    help="the models answer at least this share (abstention)")
    ap.add_argument("--min-coverage-card", type=float_in(0, 1), default=0.98,
                    help="the same for the card model")
    ap.add_argument("--card-fast-wells", type=int_in(0, 100000), default=200, help="near-resonant wells "
                    "(scripts/diagnosis_fast_wells.py, seed 31) added to the card model's "
                    "training set (0: none)")
    ap.add_argument("--power-wide-units", type=int_in(0, 100000), default=0, help="wells on pumping "
                    "units of other proportions (scripts/diagnosis_wide_units.py, seed 41) "
                    "added to both power CNNs' training sets (default 0: none, as shipped)")
    ap.add_argument("--card-high-rate-wells", type=int_in(0, 100000), default=150, help="high-rate wells "
                    "(pump sized for 80-300 m^3/d) the card models are also trained on "
                    "(scripts/diagnosis_high_rate_wells.py, seed 51); 0: none")
    ap.add_argument("--card-slow-wells", type=int_in(0, 100000), default=150, help="slow, well-damped "
                    "wells (scripts/diagnosis_slow_wells.py, seed 41: N/N_0 0.03-0.12, Gibbs "
                    "damping 0.3-0.8, 4 states a well) added to the card model's training set "
                    "(0: none)")
    ap.add_argument("--workers", type=int_in(1, 1024), default=2)
    ap.add_argument("--workdir", default="/tmp/rodpump-builtin")
    ap.add_argument("--train-dir", help="use this existing training set instead of step 1")
    ap.add_argument("--test-dir", help="use this existing held-out set instead of step 2")
    ap.add_argument("--kind", default="svm", help="card model: svm, gbm or best")
    ap.add_argument("--models", default=str(ROOT / "src/rodpump/diagnosis/models"))
    ap.add_argument("--docs", default=str(ROOT / "docs/diagnosis"))
    ap.add_argument("--studies", default=str(ROOT / "docs/studies"), help="where the presets "
                    "and robustness studies (docs/studies/) write their results")
    ap.add_argument("--skip", default="", help="comma-separated steps to skip: "
                    "power,power-all,card,card12,evaluate,card-evaluate,presets,robustness,"
                    "baseline")
    a = ap.parse_args()
    skip = set(a.skip.split(","))
    work = Path(a.workdir)
    train = Path(a.train_dir) if a.train_dir else work / "train"
    test = Path(a.test_dir) if a.test_dir else work / "test"
    if not a.train_dir:
        run(["dataset", "generate", "--n", a.n_train, "--out", train, "--seed", a.seed,
             "--per-well", a.per_well, "--workers", a.workers, "--quiet"])
    if not a.test_dir:
        run(["dataset", "generate", "--n", a.n_test, "--out", test, "--seed", a.seed + 1,
             "--per-well", a.per_well, "--workers", a.workers, "--quiet"])
    models = Path(a.models)
    baseline = None if (a.no_baseline or a.power_kind == "svm") else work / "power-svm.json.gz"
    if a.power_merge not in ("pump", "none"):
        sys.exit(f"--power-merge = {a.power_merge!r} is not one of pump, none")
    extra = ["--epochs", a.epochs] if a.power_kind == "cnn" else []
    common = ["--source", "power", "--kind", a.power_kind, "--augment", a.augment_power,
              "--seed", a.seed, "--min-coverage", a.min_coverage, *extra]
    if a.power_wide_units > 0 and not {"power", "power-all"} <= skip:
        wp = work / f"wide-41-{a.power_wide_units}.parquet"
        if not wp.is_file():
            work.mkdir(parents=True, exist_ok=True)
            cmd = [sys.executable, str(ROOT / "scripts/diagnosis_wide_units.py"),
                   "--out", str(wp), "--wells", str(a.power_wide_units), "--seed", "41"]
            print(time.strftime("%H:%M:%S"), "$", " ".join(cmd[1:]), file=sys.stderr,
                  flush=True)
            env = dict(os.environ)
            env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
            subprocess.run(cmd, check=True, env=env)
        common += ["--extra-data", wp]
    if "power-all" not in skip:
        run(["diagnose", "train", "--data", train, "--out", models / "power-all.json.gz",
             *common])
    if "power" not in skip:
        nine = (["--merge-states", "pump"] if a.power_merge == "pump"
                else ["--states", COMMON])
        run(["diagnose", "train", "--data", train, "--out", work / "power-nine.json.gz",
             *common, *nine])
        run(["diagnose", "combine", "--models",
             f"{work / 'power-nine.json.gz'},{models / 'power-all.json.gz'}",
             "--merge-states", "pump", "--out", models / "power.json.gz"])
    if "card" not in skip:
        fast = []
        parts = []
        for n, script, seed, tag in ((a.card_fast_wells, "diagnosis_fast_wells.py", 31, "fast"),
                                     (a.card_slow_wells, "diagnosis_slow_wells.py", 41, "slow"),
                                     (a.card_high_rate_wells, "diagnosis_high_rate_wells.py",
                                      51, "rate")):
            if n <= 0:
                continue
            fp = work / f"{tag}-{seed}-{n}.parquet"
            if not fp.is_file():
                work.mkdir(parents=True, exist_ok=True)
                cmd = [sys.executable, str(ROOT / "scripts" / script),
                       "--out", str(fp), "--wells", str(n), "--seed", str(seed)]
                print(time.strftime("%H:%M:%S"), "$", " ".join(cmd[1:]), file=sys.stderr,
                      flush=True)
                env = dict(os.environ)
                env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
                subprocess.run(cmd, check=True, env=env)
            parts.append(fp)
        if len(parts) == 1:
            fast = ["--extra-data", parts[0]]
        elif parts:
            # --extra-data takes one file: the fast and slow wells' rows in one Parquet file
            import pyarrow as pa
            import pyarrow.parquet as pq

            fp = work / ("card-extra-" + "-".join(p.stem for p in parts) + ".parquet")
            tabs = [pq.read_table(p) for p in parts]
            pq.write_table(pa.concat_tables(tabs, promote_options="default"), fp,
                           compression="zstd")
            fast = ["--extra-data", fp]
        run(["diagnose", "train", "--data", train, "--out", models / "card.json.gz",
             "--source", "card", "--kind", a.kind, "--augment", a.augment_card, "--seed", a.seed,
             "--min-coverage", a.min_coverage_card, "--states", COMMON, *fast])
        if "card12" not in skip:
            run(["diagnose", "train", "--data", train, "--out", models / "card-12.json.gz",
                 "--source", "card", "--kind", a.kind, "--augment", a.augment_card,
                 "--seed", a.seed, "--min-coverage", a.min_coverage_card, "--states", TWELVE])
            # (the extra wells take the nine common states only: `diagnose train` refuses
            # an extra set without samples of the three others)
    if "evaluate" not in skip:
        docs = Path(a.docs)
        run(["diagnose", "evaluate", "--model", models / "power.json.gz", "--data", test,
             "--out", docs / "heldout-power"])
        run(["diagnose", "evaluate", "--model", models / "power-all.json.gz", "--data", test,
             "--out", docs / "heldout-power-all"])
        run(["diagnose", "evaluate", "--model", models / "power-all.json.gz", "--data", test,
             "--states", COMMON, "--out", docs / "heldout-power-all-common"])
        if "card-evaluate" not in skip:
            run(["diagnose", "evaluate", "--model", models / "card.json.gz", "--data", test,
                 "--out", docs / "heldout-card"])
            if (models / "card-12.json.gz").is_file() and "card12" not in skip:
                run(["diagnose", "evaluate", "--model", models / "card-12.json.gz", "--data",
                     test, "--out", docs / "heldout-card-12"])
        summarise(docs, NAMES[:-1], train, test, a)
    for step, extra in (("presets", []), ("robustness", ["--data", str(test)])):
        if step in skip:
            continue
        cmd = [sys.executable, str(ROOT / "docs" / "studies" / f"{step}.py"), "--power-model",
               str(models / "power.json.gz"), "--card-model", str(models / "card.json.gz"),
               "--out", str(Path(a.studies) / f"{step}.json"), *extra]
        print(time.strftime("%H:%M:%S"), "$", " ".join(cmd[1:]), file=sys.stderr, flush=True)
        if subprocess.run(cmd).returncode:
            sys.exit(f"step {step} failed")
    # last (the shipped models are complete without it): the seed's SVM on the power curve,
    # same set and augmentation, evaluated on the same held-out wells, not shipped
    if baseline is not None and "baseline" not in skip:
        run(["diagnose", "train", "--data", train, "--out", baseline, "--source", "power",
             "--kind", "svm", "--augment", a.augment_power, "--seed", a.seed,
             "--min-coverage", a.min_coverage])
        docs = Path(a.docs)
        run(["diagnose", "evaluate", "--model", baseline, "--data", test,
             "--out", docs / "heldout-power-svm"])
        summarise(docs, NAMES, train, test, a)


def summarise(docs, names, train, test, a):
    summary = {}
    for name in names:
        f = docs / name / "metrics.json"
        if not f.exists():
            continue
        m = json.loads(f.read_text())
        summary[name] = {k: m[k] for k in ("n", "accuracy", "macro_recall", "coverage",
                                           "accuracy_answered")}
    summary["commands"] = {"train_set": str(train), "test_set": str(test), "args": vars(a)}
    (docs / "builtin-models.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(json.dumps(summary, indent=1))
    md = ROOT / "docs" / "diagnosis.md"
    if docs.resolve() == (ROOT / "docs" / "diagnosis").resolve() and md.is_file():
        write_heldout_table(md, docs)


#: the held-out reports in the user documentation: (folder, model, what it answers, scored on)
HELDOUT_ROWS = (
    ("heldout-power", "`builtin:power` (default for power curves)", "9 common states",
     "the 9 states' samples"),
    ("heldout-power-all", "`builtin:power-all`", "18 states", "all samples"),
    ("heldout-power-all-common", "`builtin:power-all`", "18 states", "the 9 states' samples"),
    ("heldout-card", "`builtin:card` (default for surface cards)", "9 common states",
     "the 9 states' samples"),
    ("heldout-card-12", "`builtin:card-12`", "12 states (the 9, tubing leak, heavy oil, "
     "flowing well)", "the 12 states' samples"),
    ("heldout-power-svm", "power SVM of Chapter 2 (baseline, not shipped)", "18 states",
     "all samples"),
)
BEGIN = "<!-- held-out table: begin (written by scripts/train_builtin_models.py) -->"
END = "<!-- held-out table: end -->"


def heldout_markdown(docs) -> str:
    """The held-out tables of docs/diagnosis.md from the reports in ``docs``."""
    rows, per = [], {}
    for name, model, answers, scored in HELDOUT_ROWS:
        f = docs / name / "metrics.json"
        if not f.exists():
            continue
        m = json.loads(f.read_text())
        rows.append(f"| {model} | {answers} | {scored} | {m['n']} | {m['accuracy']:.3f} | "
                    f"**{m['macro_recall']:.3f}** | {m['coverage']:.2f} | "
                    f"{m['accuracy_answered']:.3f} |")
        if name in ("heldout-power", "heldout-card", "heldout-card-12", "heldout-power-all"):
            per[name] = m
    out = ["| model | answers | scored on | held-out samples | accuracy | macro recall | "
           "coverage | accuracy answered |", "|---|---|---|---|---|---|---|---|", *rows, ""]
    states = sorted(set().union(*(set(m["recall"]) for m in per.values()))) if per else []
    cols = [n for n in ("heldout-power", "heldout-card", "heldout-card-12", "heldout-power-all")
            if n in per]
    title = {"heldout-power": "power (9)", "heldout-card": "card (9)",
             "heldout-card-12": "card (12)", "heldout-power-all": "power-all (18)"}
    out += ["Recall / precision per state:", "",
            "| state | " + " | ".join(title[c] for c in cols) + " |",
            "|---|" + "---|" * len(cols)]
    for st in states:
        cells = []
        for c in cols:
            r, pr = per[c]["recall"].get(st), per[c]["precision"].get(st)
            cells.append("-" if r is None else
                         f"{r:.2f} / {'-' if pr is None else format(pr, '.2f')}")
        out.append(f"| {st} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def write_heldout_table(md, docs) -> None:
    """Rewrite the held-out block of ``md`` (between :data:`BEGIN` and :data:`END`)."""
    text = md.read_text()
    i, j = text.find(BEGIN), text.find(END)
    if i < 0 or j < i:
        return
    md.write_text(text[:i + len(BEGIN)] + "\n" + heldout_markdown(docs) + "\n" + text[j:])


if __name__ == "__main__":
    sys.exit(run_script(main))
