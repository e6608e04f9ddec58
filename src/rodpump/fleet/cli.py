"""``rodpump fleet``: the store, ingest, analysis on arrival, alarms, emulator and report."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

from rodpump.cli import float_in, int_in, quantity_in
from rodpump.errors import ParameterError

DEFAULT_DB = "fleet.sqlite"


def _store(args, must_exist: bool = False):
    """The store of ``--db``; ``must_exist``: a command that only reads it refuses a SQLite
    file that is not there (a typo would otherwise answer from a new, empty store)."""
    try:
        import alembic  # noqa: F401
        import sqlalchemy  # noqa: F401
    except ImportError as e:
        raise ParameterError(f"rodpump fleet needs the 'fleet' extra ({e.name} is missing): "
                             "pip install 'rodpump[fleet]'") from None
    from rodpump.fleet.store import open_store

    return open_store(args.db, must_exist=must_exist)


def _cmd_add_well(args) -> int:
    from rodpump.config import params_to_toml, resolve_params

    given = args.preset is not None or args.params is not None or bool(args.set)
    p = resolve_params(args.preset, args.params, args.set) if given else None
    rating = args.gearbox_rating  # Nm (quantity_in)
    with _store(args) as st:
        st.add_well(args.well, None if p is None else params_to_toml(p), rating)
    print(f"well {args.well} registered in {args.db}"
          + ("" if p is None else f" with the equipment of {p.name}"))
    return 0


def _cmd_ingest(args) -> int:
    from rodpump.fleet.analyze import analyze_pending
    from rodpump.fleet.ingest import ingest

    with _store(args) as st:
        rep = ingest(st, args.paths, well=args.well, source=args.source, units=args.units,
                     progress=not args.quiet, workers=args.workers)
        print(f"ingest: {rep}")
        for path, reason in rep.errors[:20]:
            print(f"  refused {path}: {reason}")
        if len(rep.errors) > 20:
            print(f"  ... {len(rep.errors) - 20} more (all in the store's ingest_errors)")
        if not args.no_analyze:
            a = analyze_pending(st, workers=args.workers, scheduler=args.scheduler,
                                progress=not args.quiet)
            print(f"analyse: {a}")
    if rep.errors and not (rep.added or rep.duplicates):
        print(f"rodpump: error: PATH: every file was refused ({len(rep.errors)}; the reasons "
              f"above): nothing stored", file=sys.stderr)
        return 2
    return 0


def _cmd_analyze(args) -> int:
    from rodpump.fleet.analyze import analyze_pending

    with _store(args, must_exist=True) as st:
        t0 = time.perf_counter()
        a = analyze_pending(st, workers=args.workers, scheduler=args.scheduler,
                            batch_size=args.batch_size, progress=not args.quiet,
                            pump_cards=not args.no_pump_card)
        print(f"analyse: {a} in {time.perf_counter() - t0:.1f} s")
    return 0


def _alarm_rules(args):
    """The alarm rules of the command's options; a refused value is named by its option
    (``--persist-k = 4 ...``), not by the rule's field."""
    from rodpump.fleet.alarms import AlarmRules

    opts = {"n_cards": args.n_cards, "persist_k": args.persist_k, "persist_m": args.persist_m,
            "fillage_set_point": args.fillage_set_point, "card_missing_h": args.card_missing_h}
    try:
        return AlarmRules(**opts)
    except ParameterError as e:
        msg = str(e)
        for k in opts:
            if msg.startswith(f"{k} = "):
                tail = " (at most --persist-m)" if k == "persist_k" else ""
                raise ParameterError(f"--{k.replace('_', '-')}{msg[len(k):]}{tail}") from None
        raise


def _cmd_alarms(args) -> int:
    from rodpump.fleet.alarms import evaluate_alarms, wells_to_look_at

    rules = _alarm_rules(args)
    with _store(args, must_exist=True) as st:
        n = evaluate_alarms(st, rules)
        ranked = wells_to_look_at(st)
    if args.json:
        print(json.dumps({"alarms": n, "wells": ranked}, indent=1, default=str))
        return 0
    from rodpump.units import text_in

    print(f"{n} alarms; {len(ranked)} wells to look at (most urgent first):")
    for e in ranked:
        print(f"  {e['well']:16s} severity {e['severity']}  since {e['since']:%Y-%m-%d %H:%M}  "
              f"last state {e['last_state']}")
        for a in e["alarms"]:
            print(f"      {a['rule']}: {text_in(a['reason'], args.units)}")
    return 0


def _cmd_trend(args) -> int:
    from rodpump.fleet.alarms import trend

    with _store(args, must_exist=True) as st:
        rows = trend(st, args.well)
    if not rows:
        raise ParameterError(f"WELL = {args.well!r}: no analysed measurements of that well in "
                             f"{args.db}")
    keys = ("measured_at", "state", "confidence", "pprl_N", "mprl_N", "fillage",
            "peak_torque_Nm", "production_m3d")
    from rodpump.units import table_in, to_field

    # field units: lb, in-lb, bbl/d (the SI values over the units' definitions)
    field = {"pprl_N": ("pprl_lb", to_field(1.0, "lb")), "mprl_N": ("mprl_lb", to_field(1.0, "lb")),
             "peak_torque_Nm": ("peak_torque_in_lb", to_field(1.0, "in-lb")),
             "production_m3d": ("production_bbl_d", to_field(1.0, "bbl"))}
    head, cells = table_in(keys, rows, args.units, field, ".4g")
    for line in [head, *cells]:
        print(",".join(line))
    return 0


def _cmd_emulate(args) -> int:
    from rodpump.fleet.emulate import emulate_fleet

    tr = emulate_fleet(args.out, wells=args.wells, days=args.days,
                       cards_per_day=args.cards_per_day, seed=args.seed,
                       fault_share=args.fault_share, progress=not args.quiet)
    faulty = sum(1 for w in tr["wells"].values() if w["state"])
    print(f"emulated {len(tr['wells'])} wells x {args.days:g} days ({faulty} develop a fault) "
          f"into {args.out}: cards in one folder per well, equipment in wells/, the truth in "
          "truth.json")
    return 0


def _cmd_score(args) -> int:
    from rodpump.fleet.emulate import score_alarms

    try:
        with open(args.truth, encoding="utf-8") as fh:
            truth = json.load(fh)
    except (OSError, ValueError) as e:
        why = (e.strerror if isinstance(e, OSError) and e.strerror else
               f"not a JSON file ({str(e).splitlines()[0]})")
        raise ParameterError(f"--truth = {args.truth!r}: {why}; give the truth.json of "
                             f"`rodpump fleet emulate`") from None
    with _store(args, must_exist=True) as st:
        try:
            sc = score_alarms(st, truth, max_delay_d=args.max_delay)
        except ParameterError as e:
            if not str(e).startswith("truth: "):
                raise
            raise ParameterError(f"--truth = {args.truth!r}: "
                                 f"{str(e).removeprefix('truth: ')}") from None
    d = sc["detected_share"]
    print(f"faults detected within {args.max_delay:g} d: {sc['detected_within']} of "
          f"{sc['faulty_wells']} ({'-' if d is None else f'{100 * d:.0f} %'}); false alarms "
          f"{sc['false_alarms']} ({sc['false_alarms_per_well_month']:.2f} per well-month)")
    if args.json:
        print(json.dumps(sc, indent=1, default=str))
    return 0


def _cmd_report(args) -> int:
    from rodpump.fleet.report import write_report

    with _store(args, must_exist=True) as st:
        path = write_report(st, args.out, well=args.well, units=args.units)
    print(f"wrote {path}")
    return 0


def _cmd_watch(args) -> int:
    from rodpump.fleet.alarms import evaluate_alarms, wells_to_look_at
    from rodpump.fleet.analyze import analyze_pending
    from rodpump.fleet.ingest import ingest
    from rodpump.fleet.store import open_store

    st = open_store(args.db)
    print(f"watching {', '.join(args.paths)} every {args.interval:g} s (Ctrl-C stops)",
          flush=True)
    try:
        n = 0
        while args.cycles is None or n < args.cycles:
            rep = ingest(st, args.paths, well=args.well)
            if rep.added:
                a = analyze_pending(st)
                evaluate_alarms(st)
                top = wells_to_look_at(st)[:3]
                print(f"{time.strftime('%H:%M:%S')} {rep.added} new, {a.analysed} analysed; "
                      f"top: {', '.join(e['well'] for e in top) or '-'}", flush=True)
            n += 1
            if args.cycles is None or n < args.cycles:
                time.sleep(args.interval)
    except KeyboardInterrupt:
        pass
    finally:
        st.close()
    return 0


def add_commands(sub, well_args) -> None:
    """Register ``rodpump fleet ...``."""
    fp = sub.add_parser("fleet", help="fleet surveillance: store, ingest, analysis on arrival, "
                                      "trends, alarms, emulator, report")
    db_help = ("the store: a SQLite file (created on first use) or a postgresql+psycopg:// "
               f"URL (default $RODPUMP_FLEET_DB or {DEFAULT_DB})")
    # --db before the command (`rodpump fleet --db F alarms`) or after it (the command's wins)
    fp.add_argument("--db", default=os.environ.get("RODPUMP_FLEET_DB", DEFAULT_DB),
                    help=db_help + "; also accepted after the command")
    fsub = fp.add_subparsers(dest="fleet_cmd", required=True)

    def db(sp):
        sp.add_argument("--db", default=argparse.SUPPRESS, help=db_help)

    def workers(sp):
        sp.add_argument("--workers", type=int_in(0, 256), default=0,
                        help="read files in N processes and analyse on a local Dask cluster "
                             "of N processes (default 0: in this process)")
        sp.add_argument("--scheduler", default=None,
                        help="address of a running Dask scheduler, e.g. tcp://host:8786")

    def units(sp):
        sp.add_argument("--units", choices=("si", "field"), default="si",
                        help="units of the output: si (kN, kNm, m3/d) or field (lb, in-lb / "
                             "kin-lb, bbl/d)")

    sp = fsub.add_parser("add-well", help="register a well with its equipment")
    db(sp)
    sp.add_argument("well", help="well name")
    well_args(sp)
    sp.add_argument("--gearbox-rating", type=quantity_in(0, 1e7, "Nm", lo_open=True),
                    default=None, help="gear reducer rating, e.g. '320 kin-lb' or '36 kNm'")
    sp.set_defaults(func=_cmd_add_well, preset=None)

    sp = fsub.add_parser("ingest", help="store measured files (idempotent) and analyse them")
    db(sp)
    sp.add_argument("paths", nargs="+", metavar="PATH", help="files, folders or glob patterns")
    sp.add_argument("--well", default=None, help="the well of every file (default: from the "
                                                  "file's metadata, name or folder)")
    sp.add_argument("--source", choices=("card", "power"), default=None,
                    help="what the files hold (default: from each file's columns)")
    sp.add_argument("--units", choices=("si", "field"), default=None,
                    help="units of columns without a unit in the header: si (m, N) or field "
                         "(in, lb); default: from the header, else guessed and reported")
    sp.add_argument("--no-analyze", action="store_true", help="store only")
    sp.add_argument("--quiet", action="store_true", help="no progress bars")
    workers(sp)
    sp.set_defaults(func=_cmd_ingest)

    sp = fsub.add_parser("analyze", help="analyse every stored measurement not yet analysed")
    db(sp)
    workers(sp)
    sp.add_argument("--batch-size", type=int_in(1, 100000), default=2000,
                    help="measurements analysed and stored per transaction (default 2000)")
    sp.add_argument("--no-pump-card", action="store_true",
                    help="diagnosis and loads only (no wave-equation pump card)")
    sp.add_argument("--quiet", action="store_true", help="no progress bars")
    sp.set_defaults(func=_cmd_analyze)

    sp = fsub.add_parser("alarms", help="evaluate the alarm rules; list the wells to look at")
    db(sp)
    sp.add_argument("--n-cards", type=int_in(1, 1000), default=3,
                    help="consecutive cards to raise or clear a set-point alarm (fillage, "
                         "torque, rod stress; default 3)")
    sp.add_argument("--persist-k", type=int_in(1, 1000), default=2,
                    help="card_changed / state_changed raise when the change is on K of the "
                         "last M cards (default K = 2)")
    sp.add_argument("--persist-m", type=int_in(1, 1000), default=3,
                    help="... of the last M cards, and clear after M cards without it "
                         "(default M = 3)")
    sp.add_argument("--fillage-set-point", type=float_in(0, 1), default=0.7,
                    help="pump fillage below which fillage_low is raised (cleared 0.1 above "
                         "it; default 0.7)")
    sp.add_argument("--card-missing-h", type=float_in(0.01, 1e5, "h"), default=12.0,
                    help="hours without a card that raise card_missing (default 12)")
    sp.add_argument("--json", action="store_true", help="machine-readable output")
    units(sp)
    sp.set_defaults(func=_cmd_alarms)

    sp = fsub.add_parser("trend", help="a well's analyses over time (CSV on stdout)")
    db(sp)
    sp.add_argument("well", help="well name")
    units(sp)
    sp.set_defaults(func=_cmd_trend)

    sp = fsub.add_parser("emulate", help="write the card stream of an emulated fleet")
    sp.add_argument("--out", required=True, help="output folder (new, empty or an earlier "
                    "result of rodpump; docs/security.md)")
    sp.add_argument("--wells", type=int_in(1, 100000), default=20, help="wells of the fleet (default 20)")
    sp.add_argument("--days", type=float_in(0, 3650, "d", lo_open=True), default=30.0,
                    help="days of operation (default 30)")
    sp.add_argument("--cards-per-day", type=int_in(1, 1440), default=4,
                    help="cards each well sends a day (default 4)")
    sp.add_argument("--fault-share", type=float_in(0, 1), default=0.5,
                    help="share of the wells that develop a fault, 0-1 (default 0.5)")
    sp.add_argument("--seed", type=int_in(0, 2**32 - 1), default=0, help="seed of the wells and their faults "
                                                        "(default 0)")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    sp.set_defaults(func=_cmd_emulate, out_folder="out")

    sp = fsub.add_parser("score", help="alarms against an emulated fleet's truth.json")
    db(sp)
    sp.add_argument("--truth", required=True, help="the truth.json of rodpump fleet emulate")
    sp.add_argument("--max-delay", type=float_in(0, 3650, "d"), default=1.0,
                    help="a fault counts as detected when alarmed within this many days of "
                         "its onset (default 1)")
    sp.add_argument("--json", action="store_true", help="machine-readable output")
    sp.set_defaults(func=_cmd_score)

    sp = fsub.add_parser("report", help="an HTML report of the fleet or of one well")
    db(sp)
    sp.add_argument("--out", required=True, help="the HTML file to write")
    sp.add_argument("--well", default=None, help="a report of this well (default: the fleet)")
    units(sp)
    sp.set_defaults(func=_cmd_report)

    sp = fsub.add_parser("watch", help="ingest and analyse a folder as files arrive")
    db(sp)
    sp.add_argument("paths", nargs="+", metavar="PATH", help="folders (or files, glob "
                                                              "patterns) to scan")
    sp.add_argument("--well", default=None, help="the well of every file (default: from the "
                                                 "file's metadata, name or folder)")
    sp.add_argument("--interval", type=float_in(0.1, 86400, "s"), default=30.0, help="seconds between scans")
    sp.add_argument("--cycles", type=int_in(1, 10**9), default=None, help="stop after N scans")
    sp.set_defaults(func=_cmd_watch)

