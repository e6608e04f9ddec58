"""``rodpump diagnose train | combine | evaluate | predict``: argument parsing and output.

Training and combining are :func:`rodpump.diagnosis.training.train` and
:func:`~rodpump.diagnosis.training.combine`; this module only maps their parameters to flags.
"""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

import numpy as np

from rodpump.cli import float_in, int_in, read_quantity
from rodpump.errors import ParameterError


def _check_source(s):
    if s not in ("power", "card"):
        raise ParameterError(f"--source = {s!r} is not one of power, card")
    return s


#: parameters of :mod:`rodpump.diagnosis.training` -> the flags of ``diagnose train |
#: combine | evaluate`` (its errors name the parameters; the CLI reports them as flags)
_FLAGS = {"data": "--data", "out": "--out", "source": "--source", "kind": "--kind",
          "states": "--states", "augment": "--augment", "signals": "--signals",
          "grid": "--grid", "min_coverage": "--min-coverage", "epochs": "--epochs",
          "merge_states": "--merge-states", "extra_data": "--extra-data",
          "models": "--models", "weights": "--weights", "field_cards": "--field-cards",
          "labels": "--labels", "label_map": "--label-map", "field_weight": "--field-weight",
          "cv": "--cv"}
_FLAG_RE = re.compile(r"(?<![\w-])(" + "|".join(sorted(_FLAGS, key=len, reverse=True))
                      + r")(?= =| >|:| \(in|\)|$)")


def _with_flags(e: ParameterError) -> ParameterError:
    """A :mod:`~rodpump.diagnosis.training` error with its parameter names as CLI flags."""
    return ParameterError(_FLAG_RE.sub(lambda m: _FLAGS[m.group(1)], str(e)))


def _cmd_combine(args) -> int:
    from rodpump.diagnosis.training import combine

    try:
        d = combine(args.models, args.out, args.merge_states, args.weights)
    except ParameterError as e:
        raise _with_flags(e) from None
    print(f"{d['source']} ensemble of {len(d['members'])} models over {len(d['classes'])} "
          f"states, abstention threshold {d['threshold']:.2f}; wrote {args.out}")
    return 0


def _cmd_train(args) -> int:
    def log(s):
        print(s, file=sys.stderr, flush=True)

    from rodpump.cli import check_out_file_writable
    from rodpump.diagnosis.training import train

    check_out_file_writable("--out", args.out)   # before the training, not after it
    try:
        m = train(args.data, args.out, source=args.source, kind=args.kind, states=args.states,
                  augment=args.augment, signals=args.signals, grid=args.grid,
                  min_coverage=args.min_coverage, seed=args.seed, log=log, epochs=args.epochs,
                  merge_states=args.merge_states, extra_data=args.extra_data,
                  trust_pickle=args.trust_pickle, field_cards=args.field_cards,
                  labels=args.labels, label_map=args.label_map,
                  field_weight=args.field_weight)
    except ParameterError as e:
        raise _with_flags(e) from None
    md = m.metadata
    print(f"{m.source} {m.kind}: CV balanced accuracy by well {md['cv_balanced_accuracy']:.3f}, "
          f"abstention threshold {md['abstention']['threshold']:.2f} (coverage "
          f"{md['abstention']['coverage']:.2f}); wrote {args.out}")
    if md.get("field_cards"):
        fc = md["field_cards"]
        print(f"trained on {md['trained_on']}: {fc['n_cards']} field cards of {fc['source']} "
              f"(sha256 {fc['sha256'][:12]}), {fc['n_refused']} refused"
              + (f"; simulated set {md['training_set']}" if md.get("training_set") else "")
              + "; score it on field cards by `diagnose evaluate --field-cards ... --cv K`, "
              "not on its own cards")
    return 0


def _load_model(path, source, trust_pickle=False):
    """The model of ``--model`` (a file, ``builtin:NAME``, or None: the built-in model of
    ``source``)."""
    from rodpump.diagnosis.api import resolve_model

    m = resolve_model(path, source, trust_pickle=trust_pickle)
    if path is not None and source and m.source != source:
        raise ParameterError(f"--model = {path!r} diagnoses from {m.source}, not from "
                             f"--source {source}")
    return m


def _cmd_evaluate(args) -> int:
    from rodpump.diagnosis import data as D
    from rodpump.diagnosis.evaluate import evaluate_model, seed_table8_side_by_side
    from rodpump.diagnosis.training import inputs_checked, select_states

    trust = getattr(args, "trust_pickle", False)
    if getattr(args, "field_cards", None) is not None:
        try:
            return _evaluate_field_cards(args, trust)
        except ParameterError as e:
            raise _with_flags(e) from None
    if args.data is None:
        raise ParameterError("--data: give a labelled set (or --field-cards PATH)")
    if getattr(args, "cv", None) is not None:
        raise ParameterError("--cv cross-validates on field cards: give --field-cards PATH")
    m = _load_model(args.model, args.source, trust)
    if args.signals not in ("measured", "true"):
        raise ParameterError(f"--signals = {args.signals!r} is not one of measured, true")
    samples = D.load_samples(args.data, trust_pickle=trust)
    n_all = len(samples)
    states = args.states
    if states is None:
        # samples of states the model does not know are left out (and counted)
        have = set(map(str, D.labels(samples)))
        states = ",".join(c for c in m.classes if c in have)
        if not states:
            raise ParameterError(f"--data = {args.data!r} has no sample of the states the "
                                 f"model knows ({', '.join(m.classes)})")
    samples = select_states(samples, states, "--states")
    # a record the input checks refuse (e.g. a card that does not close after an extreme
    # sensor lag) is left out and listed, as in `train`, instead of aborting the whole set
    X, y, _, refused = inputs_checked(samples, m.source, args.signals == "measured")
    res = evaluate_model(m, X, y)
    res["n_left_out_unknown_states"] = int(n_all - len(samples))
    res["n_refused_by_input_checks"] = len(refused)
    res["refused"] = refused[:50]
    if refused:
        print(f"rodpump: {len(refused)} of {len(samples)} records refused by the input checks "
              f"and left out (first: {refused[0]})", file=sys.stderr)
    res["signals"] = args.signals
    res["table8"] = seed_table8_side_by_side(res)
    res["data"] = str(args.data)
    _write_metrics(args.out, res, f"{m.source} {m.kind} on {args.data}")
    return 0


def _evaluate_field_cards(args, trust) -> int:
    """``evaluate --field-cards PATH``: ``--cv K`` cross-validated training on the cards
    (plus ``--data``), else the ``--model`` scored on them."""
    from rodpump.diagnosis.evaluate import evaluate_model
    from rodpump.diagnosis.field_cards import read_field_cards
    from rodpump.diagnosis.training import cross_validate

    def log(s):
        print(s, file=sys.stderr, flush=True)

    if args.cv is None:
        m = _load_model(args.model, args.source or "card", trust)
        if m.source != "card":
            raise ParameterError(f"--model = {args.model!r} diagnoses from {m.source}; field "
                                 "cards need a card model")
        states = args.states or ",".join(m.classes)
        fc = read_field_cards(args.field_cards, args.labels, args.label_map, states,
                              min_per_state=1, log=log)
        res = evaluate_model(m, fc.X, fc.y)
        res["field_cards"] = fc.summary()
        res["model_name"] = str(args.model or "builtin:card")
        title = f"{res['model_name']} on {Path(args.field_cards).name}"
    else:
        if args.model is not None:
            raise ParameterError("--model: --cv trains its own model on each fold (give "
                                 "--data to train beside a simulated set); drop --model")
        fc = read_field_cards(args.field_cards, args.labels, args.label_map, args.states,
                              log=log)       # cross_validate refuses fewer than K a state
        res = cross_validate(fc, args.cv, data=args.data, states=args.states,
                             field_weight=args.field_weight, seed=args.seed,
                             min_coverage=args.min_coverage, signals=args.signals,
                             log=log, trust_pickle=trust)
        title = (f"{args.cv}-fold CV on {Path(args.field_cards).name}"
                 + (f" + {Path(args.data).name}" if args.data else ""))
    _write_metrics(args.out, res, title)
    return 0


def _write_metrics(out_arg, res, title) -> None:
    """``evaluate``'s output: metrics.json, confusion.png and the summary lines."""
    from rodpump.diagnosis.evaluate import confusion_png
    from rodpump.io import write_json

    out = Path(out_arg)
    try:
        out.mkdir(parents=True, exist_ok=True)
        write_json(out / "metrics.json", res)
        confusion_png(res, out / "confusion.png", title)
    except OSError as e:
        raise ParameterError(f"--out = {out_arg!r}: cannot write there ({e.strerror or e})") \
            from None
    if res.get("cv"):
        print(f"{title}: cross-validated (every card scored by a model that never saw it)")
    print(f"accuracy {res['accuracy']:.3f}  macro recall {res['macro_recall']:.3f}  coverage "
          f"{res['coverage']:.2f}  on {res['n']} samples; wrote {out / 'metrics.json'}, "
          f"{out / 'confusion.png'}")
    for c, r in res["recall"].items():
        if r is not None:
            p = res["precision"][c]
            print(f"  {c:24s} recall {r:.3f}  precision "
                  f"{'-' if p is None else format(p, '.3f')}  n={res['support'][c]}")


def _plot(path, rec, d, X):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from rodpump.io import atomic_open

    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    if d.source == "known_well":
        from rodpump.diagnosis.reference import align_to_reference

        n = X.shape[1] // 2
        ph = np.arange(n) / n
        m_al, _ = align_to_reference(X[:1, :n], X[:1, n:])
        ax.plot(ph, m_al[0] / 1e3, lw=1.0, label="measured (aligned)")
        ax.plot(ph, X[0, n:] / 1e3, lw=1.2, label="normal cycle of the well (simulated)")
        ax.set_xlabel("cycle phase from the bottom of the stroke [-]")
        ax.set_ylabel("motor power [kW]")
        ax.legend(fontsize=7)
    elif d.source == "power":
        from rodpump.diagnosis.features import _lowpass

        p = X[0]
        ph = np.arange(p.size) / p.size
        ax.plot(ph, p / 1e3, lw=0.8, color="0.5", label="power (resampled cycle)")
        s = _lowpass(X[:1], 6)[0]
        ax.plot(ph, s / 1e3, lw=1.2, label="smoothed (6 harmonics)")
        names = ("SV closes", "TV opens", "TV closes", "SV opens")
        for v, nm, mk in zip(d.valve_points, names, ("v", "^", "v", "^"), strict=True):
            i = int(round(v * p.size)) % p.size
            ax.plot(v, s[i] / 1e3, mk, ms=8, label=nm)
        ax.set_xlabel("cycle phase [-]")
        ax.set_ylabel("motor power [kW]")
    else:
        ax.plot(rec["position_m"], np.asarray(rec["load_N"]) / 1e3, lw=1.0)
        ax.set_xlabel("polished rod position [m]")
        ax.set_ylabel("load [kN]")
    ax.set_title(f"{Path(path).stem}: {d.state} ({d.confidence:.2f})", fontsize=9)
    if d.source == "power":
        ax.legend(fontsize=7)
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png", dpi=110)


from rodpump.diagnosis.data import INPUT_SUFFIXES  # noqa: E402  (predict's folder files)


def expand_inputs(inputs) -> list[str]:
    """The files named by ``predict``'s INPUT arguments: files as given, folders as their
    measured files (:data:`INPUT_SUFFIXES`, sorted, not recursive), glob patterns (``*``,
    ``?``, ``[``) as their matches (sorted).  A name that matches nothing is kept, so that
    its error ("does not exist") is reported for it."""
    import glob

    out: list[str] = []
    for f in inputs:
        p = Path(f)
        if str(f) == "-":
            out.append("-")
        elif p.is_dir():
            files = sorted(str(q) for q in p.iterdir()
                           if q.is_file() and q.suffix.lower() in INPUT_SUFFIXES
                           and not q.name.startswith("."))
            if not files:
                raise ParameterError(f"INPUT = {str(f)!r} is a folder with no measured file "
                                     f"({', '.join(INPUT_SUFFIXES)})")
            out += files
        elif not p.exists() and any(ch in str(f) for ch in "*?["):
            files = sorted(q for q in glob.glob(str(f)) if Path(q).is_file())
            if not files:
                raise ParameterError(f"INPUT = {str(f)!r} matches no file")
            out += files
        else:
            out.append(str(f))
    return out


def _reader_options(args) -> dict:
    """``predict``'s unit and sampling options as :func:`rodpump.measured.read_measured`
    keywords (checked; one-line errors)."""
    from rodpump.measured import _KNOWN, canonical_unit
    from rodpump.units import parse_quantity

    kw = {}
    for opt, key, dim in (("--position-unit", "position_unit", "m"),
                          ("--load-unit", "load_unit", "N"), ("--time-unit", "time_unit", "s"),
                          ("--power-unit", "power_unit", "W")):
        v = getattr(args, key, None)
        if v is None:
            continue
        u = canonical_unit(v)
        if not (dim == "m" and u in ("%", "frac")):
            try:
                parse_quantity(f"1 {u}", opt, dim)
            except ParameterError:
                raise ParameterError(f"{opt} = {v!r} is not a {dim} unit (allowed: "
                                     f"{', '.join(_KNOWN[dim])})") from None
        kw[key] = v
    if getattr(args, "columns", None) is not None:
        from rodpump.measured import parse_columns

        kw["columns"] = parse_columns(args.columns)
    for attr, opt, unit, lo, hi, hint, key in (
            ("sample_rate", "--sample-rate", "Hz", 0.01, 1e5, "", "sample_rate_Hz"),
            ("stroke", "--stroke", "m", 0.05, 15.0, " (e.g. '86 in', '3.5 m')", "stroke_m")):
        text = getattr(args, attr, None)
        if text is None:
            continue
        v = read_quantity(opt, text, unit, f"[{lo:g}, {hi:g}] {unit}{hint}")
        if not (math.isfinite(v) and lo <= v <= hi):
            raise ParameterError(f"{opt} = {text!r} is outside the allowed range "
                                 f"[{lo:g}, {hi:g}] {unit}{hint}")
        kw[key] = v
    return kw


def input_summary(meta: dict, kind: str) -> dict:
    """What ``predict --json`` reports about how a file was read (``input``)."""
    keep = ("format", "delimiter", "decimal_comma", "sheet", "layout", "columns",
            "columns_guessed", "units", "units_guessed", "n_samples", "cycles_in_file",
            "cycle_used", "time_from", "position_normalised", "negative_power",
            "tables_in_file", "records_in_file", "record_used", "text_columns",
            "power_phases_summed", "record", "downhole_card", "time_stamps", "spm", "stroke_m",
            "period_s",
            "sample_rate_Hz", "notes")
    o = {"kind": kind}
    o.update({k: meta[k] for k in keep if k in meta})
    return o


def _error_text(e, label) -> str:
    """One line for a refused input (a ParameterError as it is; anything else as a bug)."""
    if isinstance(e, ParameterError):
        msg = str(e)
        return msg if str(label) in msg or "--model" in msg else f"input {str(label)!r}: {msg}"
    import os

    if os.environ.get("RODPUMP_DEBUG"):
        raise e
    return (f"input {str(label)!r}: internal error {type(e).__name__}: "
            f"{str(e).splitlines()[0] if str(e) else ''} (a bug in rodpump)")


def _known_well(args):
    """``(model, reference)`` for ``--well SPEC`` (9k's known-well diagnosis), else None."""
    if getattr(args, "well", None) is None:
        return None
    if args.source not in (None, "power"):
        raise ParameterError(f"--well diagnoses power curves, not --source {args.source}")
    from rodpump.diagnosis.reference import known_well_setup

    return known_well_setup(args.well, args.model, getattr(args, "trust_pickle", False))


def _cmd_predict(args) -> int:
    from rodpump.cli import check_out_file_writable, check_out_path
    from rodpump.diagnosis.api import diagnose
    from rodpump.diagnosis.data import read_measurements

    if args.source is not None:
        _check_source(args.source)
    # the output paths before any input is read (a folder given as --summary, a file as
    # --plot): one line at once, not after every file is diagnosed
    if args.summary:
        check_out_file_writable("--summary", args.summary)
    if args.plot is not None:
        check_out_path("--plot", args.plot, folder=True)
    trust = getattr(args, "trust_pickle", False)
    if args.model is not None and getattr(args, "well", None) is None:
        _load_model(args.model, None, trust)   # a bad --model: one line before any input
    card_kind = _check_card_kind(args)
    kw = _reader_options(args)
    files = expand_inputs(args.inputs)
    models = {}
    rows = []
    known = _known_well(args)

    def refused(f, record, e):
        label = f if record is None else f"{f} [{record}]"
        msg = _error_text(e, f)
        # one line per input on stdout (its result: refused, and why); the count on stderr
        if args.json:
            o = {"file": str(f), "error": msg}
            if record is not None:
                o["record"] = record
            print(json.dumps(o), flush=True)
        else:
            why = msg
            for pre in (f"input {str(f)!r}: ", f"input {str(f)!r} "):
                if why.startswith(pre):
                    why = why[len(pre):]
                    break
            print(f"{label}: refused: {why}", flush=True)
        rows.append({"file": str(f), "record": record or "", "error": msg})

    stdin_tmp = None
    for f in files:
        try:
            if f == "-":          # the file on standard input
                import tempfile

                if stdin_tmp is None:
                    stdin_tmp = tempfile.NamedTemporaryFile(prefix="rodpump-stdin-",
                                                            delete=False)
                    stdin_tmp.write(sys.stdin.buffer.read())
                    stdin_tmp.close()
                try:
                    recs = read_measurements(stdin_tmp.name, args.units, args.source, **kw)
                except ParameterError as e:
                    raise ParameterError(str(e).replace(repr(stdin_tmp.name), "'-'")) from None
                for r in recs:
                    if isinstance(r, ParameterError):
                        r.args = (str(r).replace(repr(stdin_tmp.name), "'-'"),)
            else:
                recs = read_measurements(f, args.units, args.source, **kw)
        except (KeyboardInterrupt, MemoryError):
            raise
        except Exception as e:  # noqa: BLE001 - one file's failure must not stop the others
            if len(files) == 1 and isinstance(e, ParameterError) and not args.summary:
                raise
            refused(f, None, e)
            continue
        for rec in recs:
            if isinstance(rec, ParameterError):
                rec_name = getattr(rec, "record", None) if len(recs) > 1 else None
                if len(files) == 1 and len(recs) == 1 and not args.summary:
                    raise rec
                refused(f, rec_name, rec)
                continue
            record = (rec.get("meta") or {}).get("record") if len(recs) > 1 else None
            label = f if record is None else f"{f} [{record}]"
            try:
                src = rec["kind"]
                if known is not None and src != "power":
                    raise ParameterError(f"input {str(f)!r} is a {src} record; --well "
                                         "diagnoses power curves")
                if known is not None:
                    models.setdefault(src, known[0])
                if src not in models:
                    models[src] = _load_model(args.model, src if args.model is None else None,
                                              trust)
                m = models[src]        # (a model of another source: diagnose refuses it)
                # the one path (rodpump.diagnose): the default models by the record's
                # kind (a card's kind decided), or the model of --model / --well
                d = diagnose(rec, model=None if (args.model is None and known is None)
                             else m, card_kind=card_kind, spm=getattr(args, "spm", None),
                             reference=None if known is None else known[1],
                             trust_pickle=trust)
                X = d.inputs
            except (KeyboardInterrupt, MemoryError):
                raise
            except Exception as e:  # noqa: BLE001
                if len(files) == 1 and len(recs) == 1 and isinstance(e, ParameterError) \
                        and not args.summary:
                    if str(f) not in str(e) and "--model" not in str(e):
                        raise ParameterError(f"input {str(f)!r}: {e}") from None
                    raise
                refused(f, record, e)
                continue
            _report(args, f, record, label, rec, d, X, src, rows)
    if stdin_tmp is not None:
        Path(stdin_tmp.name).unlink(missing_ok=True)
    if args.summary:
        _write_summary(args.summary, rows)
    bad = sum(1 for r in rows if r.get("error"))
    if bad:
        print(f"rodpump: error: {bad} of {len(rows)} inputs refused (each with its reason on "
              f"the output); {len(rows) - bad} diagnosed", file=sys.stderr)
    return 2 if bad else 0


def _check_card_kind(args) -> str:
    """``--card-kind`` checked (one line naming it, exit 2, when it is not allowed)."""
    from rodpump.diagnosis.card_kind import check_card_kind

    return check_card_kind(getattr(args, "card_kind", None))


def _card_kind_line(extra) -> str:
    """The text output's line saying which card kind was assumed and why."""
    src = extra.get("card_kind_from")
    if src == "test":
        how = (f"by the card-kind test, p(pump card) = {extra['p_pump_card']:.2f}, lower load "
               f"level {extra['lower_level_ratio']:.2f} of the range")
    else:
        how = {"given": "as given by --card-kind", "model": "the kind --model reads",
               "file": "the file's columns name a downhole card"}.get(src, str(src))
    line = f"card kind: {extra['card_kind']} card ({how})"
    if extra["card_kind"] == "pump":
        line += (f"; pump-card model, its answer {extra.get('pump_model_state')!s} "
                 "(gas_lock is reported as gas_interference; rod_parting cannot be read "
                 "from a pump card)")
    return line


def _report(args, f, record, label, rec, d, X, src, rows) -> None:
    """Print (text or JSON) and, with ``--plot``, draw one diagnosed record."""
    info = input_summary(rec.get("meta") or {}, src)
    # the diagnosis' own notes (cycles found, sampling, consistency) beside the reader's
    info["notes"] = list(info.get("notes", [])) + [n for n in d.notes
                                                   if n not in info.get("notes", [])]
    guessed = info.get("units_guessed")
    if args.json:
        o = {"file": str(f), **({"record": record} if record else {}), **d.to_dict(),
             "units_guessed": guessed, "input": info}
        print(json.dumps(o, default=_json_default), flush=True)
    else:
        top = sorted(d.probabilities.items(), key=lambda kv: -kv[1])[:3]
        print(f"{label}: {d.state}  (" + ", ".join(f"{k} {v:.2f}" for k, v in top) + ")")
        if d.model:
            print(f"  model: {d.model['name']} ({d.model['kind']}, {d.model['n_states']} "
                  f"states)")
            fcs = d.model.get("field_cards")
            if fcs:
                print(f"  trained on: {d.model.get('trained_on')} ({fcs['n_cards']} labelled "
                      f"field cards of {fcs['source']}, sha256 {str(fcs['sha256'])[:12]})")
        feats = "  ".join(f"{k}={v:.3g}" for k, v in list(d.features.items())[:7])
        print(f"  features: {feats}")
        if guessed:
            print(f"  units guessed: {guessed} (override with --units, --position-unit, "
                  f"--load-unit, --time-unit, --power-unit)")
        for note in info.get("notes", []):
            if not note.startswith(("position unit guessed", "load unit guessed",
                                    "power unit guessed", "time unit guessed")):
                print(f"  note: {note.removeprefix('note: ')}")
        if d.extra.get("card_kind"):
            print("  " + _card_kind_line(d.extra))
        if info.get("cycles_in_file"):
            print(f"  note: {info['cycles_in_file']:g} cycles in the file; the last "
                  f"complete one (bottom to bottom) was diagnosed")
        if info.get("negative_power"):
            print("  note: the power goes negative (regeneration: the load drives the motor)")
        if info.get("records_in_file") and not record:
            print(f"  note: {info['records_in_file']} records in the file; "
                  f"{info.get('record_used', 'the last')} was diagnosed")
    rows.append({"file": str(f), "record": record or "", "source": src, "state": d.state,
                 "best_state": d.best_state, "confidence": d.confidence,
                 "units_guessed": guessed or "", "model": (d.model or {}).get("name", ""),
                 "card_kind": d.extra.get("card_kind", ""), "error": ""})
    if args.plot is not None:
        stem = Path(f).stem + (f"-{record.split()[0]}{record.split()[1]}"
                               if record and len(record.split()) > 1 else "")
        out = Path(args.plot) / (stem + "-diagnosis.png")
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            _plot(out, rec, d, X)
        except OSError as e:
            raise ParameterError(f"--plot = {args.plot!r}: cannot write there "
                                 f"({e.strerror or e})") from None
        if not args.json:
            print(f"  wrote {out}")


def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, (set, tuple, np.ndarray)):
        return list(o)
    return str(o)


def _write_summary(path, rows) -> None:
    """``--summary FILE``: one row per input (file, record, source, state, best_state,
    confidence, units_guessed, model, card_kind, error) as CSV, or as a JSON list when FILE
    ends with ``.json``."""
    import csv as _csv
    import io as _io

    from rodpump.io import atomic_open

    cols = ("file", "record", "source", "state", "best_state", "confidence", "units_guessed",
            "model", "card_kind", "error")
    try:
        if str(path).lower().endswith(".json"):
            text = json.dumps([{c: r.get(c, "") for c in cols} for r in rows], indent=1)
        else:
            buf = _io.StringIO()
            w = _csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore")
            w.writeheader()
            for r in rows:
                w.writerow({c: r.get(c, "") for c in cols})
            text = buf.getvalue()
        with atomic_open(path, "w") as fh:
            fh.write(text)
    except OSError as e:
        raise ParameterError(f"--summary = {str(path)!r}: cannot write there "
                             f"({e.strerror or e})") from None


def _field_card_args(p) -> None:
    p.add_argument("--field-cards", metavar="PATH", help="your labelled field cards (card "
                   "models): a folder of card files that `diagnose predict` reads, with "
                   "--labels, or an sktime .ts file (positions m, loads kN, a label a card); "
                   "docs/diagnosis.md 'Training on your own labelled cards'")
    p.add_argument("--labels", metavar="CSV", help="--field-cards folder: CSV with columns "
                   "file,state (default: PATH/labels.csv)")
    p.add_argument("--label-map", help="the cards' labels as states: FIELD_LABELS (the "
                   "public field set's 12 names) or LABEL=state,... (default: the labels are "
                   "state names)")


def add_commands(sub, well_args) -> None:
    sp = sub.add_parser("diagnose", help="fault diagnosis from power curves and cards")
    dsub = sp.add_subparsers(dest="diagnose_cmd", required=True)

    t = dsub.add_parser("train", help="train a diagnosis model on a labelled set")
    t.add_argument("--data", help="dataset directory (rodpump dataset generate); optional "
                   "with --field-cards (then: field cards only)")
    t.add_argument("--out", required=True, help="model file (.json.gz compact, .joblib full)")
    t.add_argument("--source", default="power", help="power (default) or card")
    t.add_argument("--kind", default="svm",
                   help="svm (support vector machine, default), gbm (gradient boosting), best "
                   "(both; the higher cross-validated balanced accuracy by well is kept) or cnn "
                   "(power only: a 1-D CNN; training needs PyTorch, rodpump[cnn])")
    t.add_argument("--epochs", type=int_in(2, 500), default=40, help="--kind cnn: training epochs "
                   "(default 40)")
    t.add_argument("--states", help="comma-separated states to train on (default: all in "
                   "the set)")
    t.add_argument("--merge-states", help="train on merged labels: pump (every state as "
                   "the common pump state it is: tubing leak, unanchored tubing, over/under-"
                   "counterbalanced -> normal, worn pump -> travelling_valve_leak, gas lock -> "
                   "gas_interference; heavy oil, sticking plunger, flowing well left out) or "
                   "FROM=TO,... (TO empty: left out)")
    t.add_argument("--augment", type=int_in(1, 20), default=1, help="field measurements per sample: "
                   "the set's own plus K-1 more sensor realisations (default 1)")
    t.add_argument("--signals", default="measured", help="measured (the sensor-model "
                   "records of the set, default) or true (the simulator's curves)")
    t.add_argument("--grid", default="quick", help="hyperparameter grid: quick (default) "
                   "or full")
    t.add_argument("--min-coverage", type=float_in(0, 1), default=0.9, help="abstention answers at "
                   "least this fraction of the out-of-fold samples (default 0.9)")
    t.add_argument("--seed", type=int_in(0, 2**32 - 1), default=0, help="seed of the augmentation")
    t.add_argument("--extra-data", help="training only: a further labelled set (folder or "
                   ".parquet of samples, e.g. the near-resonant wells of "
                   "scripts/diagnosis_fast_wells.py) added to --data (default: none)")
    t.add_argument("--trust-pickle", action="store_true", help="also read --data / --extra-data files that "
                   "are pickles (.joblib/.pkl): reading a pickle runs any code it holds, so "
                   "they are refused unless you made the file yourself")
    _field_card_args(t)
    t.add_argument("--field-weight", type=float_in(0, 1e6, lo_open=True),
                   help="--field-cards with --data: sample weight of every field card "
                   "(default: per state, its simulated samples over its field cards, so a "
                   "state's field cards weigh as much as its simulated samples)")
    t.set_defaults(func=_cmd_train)

    c = dsub.add_parser("combine", help="one model file averaging the probabilities of "
                        "several (an ensemble)")
    c.add_argument("--models", required=True, help="comma-separated model files or "
                   "builtin:NAME; the first one's states, features and abstention threshold "
                   "are the ensemble's")
    c.add_argument("--merge-states", help="map the other models' states onto the first's: "
                   "pump or FROM=TO,... (as train --merge-states)")
    c.add_argument("--weights", help="comma-separated positive weights (default: equal)")
    c.add_argument("--out", required=True, help="model file (.json.gz)")
    c.set_defaults(func=_cmd_combine)

    e = dsub.add_parser("evaluate", help="metrics and confusion matrix of a model on a set")
    e.add_argument("--model", help="model file, or a built-in model: builtin:power (the "
                   "nine common pump states), builtin:power-all (all 18 states), builtin:card "
                   "(default: the built-in model of --source)")
    e.add_argument("--data", help="labelled dataset directory (with --field-cards --cv: "
                   "a simulated set each fold also trains on)")
    e.add_argument("--source", help="power or card (with the built-in model)")
    e.add_argument("--states", help="comma-separated states to evaluate on (default: those "
                   "of the set that the model knows)")
    e.add_argument("--signals", default="measured", help="measured (default) or true")
    e.add_argument("--out", default="diagnosis-eval", help="output folder (metrics.json, "
                   "confusion.png)")
    e.add_argument("--trust-pickle", action="store_true", help="also read --model / --data files that "
                   "are pickles (.joblib/.pkl): reading a pickle runs any code it holds, so "
                   "they are refused unless you made the file yourself")
    _field_card_args(e)
    e.add_argument("--cv", type=int_in(2, 50), help="with --field-cards: K-fold stratified "
                   "cross-validation on the field cards (each fold trains on the other folds' "
                   "cards, plus --data, and scores its own); without --cv, --model is scored "
                   "on the cards")
    e.add_argument("--field-weight", type=float_in(0, 1e6, lo_open=True),
                   help="--cv with --data: sample weight of every field card (default as train's)")
    e.add_argument("--min-coverage", type=float_in(0, 1), default=0.9, help="--cv: abstention "
                   "answers at least this fraction (default 0.9)")
    e.add_argument("--seed", type=int_in(0, 2**32 - 1), default=0, help="--cv: seed of the folds")
    e.set_defaults(func=_cmd_evaluate, out_folder="out")

    p = dsub.add_parser("predict", help="diagnose measured power curves or dynamometer "
                        "cards (CSV/TSV/text, JSON, .xlsx; files, folders or glob patterns)")
    p.add_argument("inputs", nargs="+", metavar="INPUT",
                   help="measured file(s), folder(s) of them, quoted glob patterns, or - "
                        "(standard input); a card "
                        "(position, load columns) or a power curve (time, power); see "
                        "docs/diagnosis.md 'Input files'")
    p.add_argument("--model", help="model file, or a built-in model: builtin:power (the "
                   "default for power curves: the nine common pump states), builtin:power-all "
                   "(all 18 states: also tubing leak, unanchored tubing, counterbalance, worn "
                   "pump, gas lock, heavy oil, sticking plunger, flowing well), builtin:card "
                   "(the default for surface cards), builtin:pump-card (the default for pump "
                   "cards); --well selects builtin:known-well")
    p.add_argument("--source", help="power or card (default: from the file's columns)")
    p.add_argument("--units", choices=("si", "field"), default=None,
                   help="units of card columns without a unit in the header: si (m, N) or "
                        "field (in, lb); default: from the header, else guessed from the "
                        "values and reported ('units guessed')")
    p.add_argument("--position-unit", help="position unit, overriding the file's: m, cm, mm, "
                   "in, ft, %% or frac (of the stroke)")
    p.add_argument("--load-unit", help="load unit, overriding the file's: N, kN, daN, lb, "
                   "klb, kgf, tf")
    p.add_argument("--time-unit", help="time unit, overriding the file's: s, ms, min")
    p.add_argument("--power-unit", help="power unit, overriding the file's: W, kW, hp")
    p.add_argument("--columns", metavar="Q=COL,...", help="which column is which when the "
                   "names do not say: position=2,load=3 or time=Zeit,power='Kanal 2' (1-based "
                   "numbers or header names; quantities position, load, time, power, angle)")
    p.add_argument("--sample-rate", help="sampling rate of records without a time column "
                   "(e.g. 50 or '50 Hz')")
    p.add_argument("--stroke", help="stroke length of a card whose position is a fraction "
                   "or percent of the stroke (e.g. '86 in', '3.5 m')")
    p.add_argument("--spm", type=float_in(0.1, 120), help="strokes per minute (default: the file's SPM "
                   "line, if any): cross-checks the period found in a power curve; a record "
                   "shorter than one cycle at this SPM is refused")
    p.add_argument("--card-kind", default="auto", help="auto (default: a surface card or a "
                   "pump (downhole) card, from the file's column names or the card's load "
                   "levels and shape), surface or pump; pump cards go to the pump-card model "
                   "(built-in models only)")
    p.add_argument("--json", action="store_true", help="one JSON object per input (a refused "
                   "input: {\"file\", \"error\"})")
    p.add_argument("--summary", metavar="FILE", help="also write one row per input to FILE "
                   "(CSV, or JSON when FILE ends with .json)")
    p.add_argument("--plot", nargs="?", const=".", metavar="DIR",
                   help="write INPUT-diagnosis.png (valve points marked) to DIR (default .)")
    p.add_argument("--well", metavar="SPEC",
                   help="the well's design (a preset name or a well file, as --preset / "
                   "--params): diagnose against the simulated normal cycle of that well "
                   "(known-well model; power curves only; docs/diagnosis.md 'Known-well "
                   "diagnosis')")
    p.add_argument("--trust-pickle", action="store_true", help="also read --model files that "
                   "are pickles (.joblib/.pkl): reading a pickle runs any code it holds, so "
                   "they are refused unless you made the file yourself")
    p.set_defaults(func=_cmd_predict)
