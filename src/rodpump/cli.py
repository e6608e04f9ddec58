"""Command-line interface: ``rodpump simulate | presets | unit-table`` and the capabilities' commands.

Bad input prints one line ``rodpump: error: ...`` naming the parameter and exits
with status 2; no traceback.
"""

from __future__ import annotations

import argparse
import math
import sys

from rodpump.errors import ParameterError, SimulationError
from rodpump.units import to_field


def _cmd_presets(args) -> int:
    from rodpump.config import preset_dict, preset_names

    for name in preset_names():
        print(f"{name:16s} {preset_dict(name).get('description', '')}")
    return 0


def check_out_path(opt: str, path, *, folder: bool) -> str:
    """Refuse an empty or unusable output path before any work is done (one line, exit 2)."""
    import os

    if path is None or str(path).strip() == "":
        raise ParameterError(f"{opt} = {path!r} is empty: give a {'folder' if folder else 'file'}"
                             f" name (use . explicitly for the current folder)")
    s = str(path)
    if "\x00" in s:
        raise ParameterError(f"{opt} = {s!r} contains a NUL character")
    try:
        max_name = os.pathconf(os.path.dirname(os.path.abspath(s)) or "/", "PC_NAME_MAX")
    except (OSError, ValueError):
        max_name = 255
    for part in s.split(os.sep):
        if len(part.encode("utf-8", "surrogateescape")) > max_name:
            raise ParameterError(f"{opt} = {s[:60]!r}...: a path component is longer than the "
                                 f"file system allows ({max_name} bytes)")
    if len(os.path.abspath(s).encode("utf-8", "surrogateescape")) > 4000:
        raise ParameterError(f"{opt} = {s[:60]!r}...: the path is longer than 4000 bytes")
    if folder and os.path.exists(s) and not os.path.isdir(s):
        raise ParameterError(f"{opt} = {s!r} is an existing file, not a folder")
    if not folder and os.path.isdir(s):
        raise ParameterError(f"{opt} = {s!r} is a folder; give a file name, e.g. {s}/table.csv")
    return s


def check_out_file_writable(opt: str, path) -> str:
    """:func:`check_out_path` for a file, and a probe that its folder takes a file: before a
    long job (training), not after it (one line, exit 2)."""
    import os
    import tempfile

    s = check_out_path(opt, path, folder=False)
    parent = os.path.dirname(os.path.abspath(s))
    try:
        os.makedirs(parent, exist_ok=True)
        with tempfile.TemporaryFile(dir=parent):
            pass
    except OSError as e:
        raise os_error_line(opt, path, e) from None
    return s


def say_if_link(opt: str, path) -> None:
    """An output path that is a symbolic link is followed: say where the files go."""
    import os

    if path is not None and os.path.islink(str(path)):
        print(f"rodpump: {opt} = {str(path)!r} is a symbolic link: writing to "
              f"{os.path.realpath(str(path))}", file=sys.stderr)


def os_error_line(opt: str, path, e: OSError) -> ParameterError:
    """A one-line error for an OS failure writing ``path`` (instead of a raw OSError)."""
    return ParameterError(f"{opt} = {str(path)!r}: cannot write there "
                          f"({e.strerror or type(e).__name__}"
                          f"{': ' + str(e.filename) if e.filename and str(e.filename) != str(path) else ''})")


def _cmd_simulate(args) -> int:
    import warnings

    from rodpump.config import resolve_params
    from rodpump.errors import WorkWarning
    from rodpump.io import check_result_folder, result_folder_lock, write_result
    from rodpump.simulator.simulation import simulate

    check_out_path("--out", args.out, folder=True)
    say_if_link("--out", args.out)
    p = resolve_params(args.preset, args.params, args.set)
    if getattr(args, "state", None):
        from rodpump.states import apply_states

        p = apply_states(p, args.state)
    log = (lambda s: print(s, file=sys.stderr, flush=True)) if not args.quiet else None
    try:
        with result_folder_lock(args.out):
            check_result_folder(args.out)
            if log:
                log(f"rodpump: simulating {p.name} ({p.rods.n_elements} rod elements)")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", WorkWarning)
                res = simulate(p, cycles=args.cycles,
                               progress=log or (lambda m: print(f"rodpump: {m}", file=sys.stderr)
                                                if m.startswith("long run") else None))
            files = write_result(res, args.out, plot=args.plot, units=args.units)
    except OSError as e:
        raise os_error_line("--out", args.out, e) from None
    s = res.summary
    state = "converged" if res.converged else (
        "NOT converged" + (" (fixed number of cycles)" if args.cycles else ""))
    print(f"{p.name}: {res.n_cycles} cycles, {state} (card change "
          f"{res.cycles[-1].card_change:.1e}), dt {res.dt_s:g} s, wall {res.wall_time_s:.1f} s")
    for line in summary_lines(s, args.units):
        print("  " + line)
    print(f"  wrote {', '.join(str(f) for f in files)}")
    if not res.converged and args.cycles is None:
        # the cycle cap was reached: the files are written (summary.json says
        # "converged": false), but the run did not reach its periodic state
        print(f"rodpump: not converged: simulation.max_cycles = {p.simulation.max_cycles} "
              f"reached before the periodic steady state (last card change "
              f"{res.cycles[-1].card_change:.2g}, level change "
              f"{res.cycles[-1].level_change_m:+.3g} m/cycle); raise simulation.max_cycles",
              file=sys.stderr)
        return NOT_CONVERGED_EXIT
    return 0


#: exit status of ``simulate`` when the result is written but the cycle cap was reached
NOT_CONVERGED_EXIT = 4


def _fillage_words(s) -> str:
    """Liquid fillage and its two parts, named (rodpump.simulator.simulation.Summary)."""
    tv = getattr(s, "fillage_tv_open", None)
    if not tv:
        return f"fillage {s.fillage:.2f}"
    return (f"fillage {s.fillage:.3f} (liquid: travelling valve open {tv:.3f} + liquid "
            f"compression {s.liquid_compression_fraction:.3f})")


def summary_lines(s, units: str = "si") -> list[str]:
    """The console summary, in SI or field units (conversion in :mod:`rodpump.units`)."""
    if units == "field":
        f = to_field
        return [
            f"SPM {s.spm:.2f}  stroke {f(s.stroke_m, 'in'):.1f} in  plunger stroke "
            f"{f(s.plunger_stroke_m, 'in'):.1f} in  {_fillage_words(s)}",
            f"PPRL {f(s.pprl_N, 'lb'):.0f} lb  MPRL {f(s.mprl_N, 'lb'):.0f} lb  peak gearbox torque "
            f"{f(s.peak_gearbox_torque_Nm, 'kin-lb'):.1f} kin-lb  CLF {s.clf:.2f}",
            f"energy {f(s.energy_per_cycle_J, 'kWh'):.4f} kWh/stroke  "
            f"{f(s.volume_per_day_m3 / 86400.0, 'bbl/d'):.1f} bbl/d  "
            + (f"{f(s.energy_per_m3_J * 0.158987294928, 'kWh'):.3f} kWh/bbl" if s.producing
               else "no production") + f"  fluid level {f(s.fluid_level_depth_m, 'ft'):.0f} ft",
        ] + [f"note: {n}" for n in s.notes]
    return [
        f"SPM {s.spm:.2f}  stroke {s.stroke_m:.3f} m  plunger stroke {s.plunger_stroke_m:.3f} m"
        f"  {_fillage_words(s)}",
        f"PPRL {s.pprl_N / 1e3:.1f} kN  MPRL {s.mprl_N / 1e3:.1f} kN  peak gearbox torque "
        f"{s.peak_gearbox_torque_Nm / 1e3:.1f} kNm  CLF {s.clf:.2f}",
        f"energy {s.energy_per_cycle_J / 1e3:.1f} kJ/cycle  {s.volume_per_day_m3:.1f} m3/d  "
        + (f"{s.energy_per_m3_J / 3.6e6:.3f} kWh/m3" if s.producing else "no production")
        + f"  fluid level {s.fluid_level_depth_m:.0f} m",
    ] + [f"note: {n}" for n in s.notes]


def _cmd_unit_table(args) -> int:
    from rodpump.config import resolve_params
    from rodpump.simulator.pumping_unit import crank_angle_convention, unit_table, write_unit_table_csv

    if args.out is not None:
        check_out_path("--out", args.out, folder=False)
    p = resolve_params(args.preset, args.params, args.set)
    tab = unit_table(p.geometry, n_points=args.points)
    if args.out is not None:
        try:
            write_unit_table_csv(tab, args.out)
        except OSError as e:
            raise os_error_line("--out", args.out, e) from None
        print(f"wrote {args.out} ({args.points} rows, stroke {tab.stroke_m:.4f} m, "
              f"{tab.unit_type} unit turning {tab.rotation_name})")
        return 0
    field = args.units == "field"
    L = "in" if field else "m"
    conv = (lambda x: to_field(x, "in")) if field else (lambda x: x)
    print(f"# {p.name}: {tab.unit_type} unit, stroke {conv(tab.stroke_m):.4f} {L}, turning "
          f"{tab.rotation_name} (rotation {tab.rotation:+d} in the seed frame), upstroke "
          f"{tab.upstroke_crank_deg:.1f} deg")
    given = getattr(p.geometry, "_rotation_given", None)
    if isinstance(given, str):
        print(f"# rotation {p.geometry.rotation_understood}")
    print(f"# {crank_angle_convention(tab.unit_type)}")
    print(f"{'crank_deg':>10s} {'position_' + L:>11s} {'fraction':>9s} {'TF_' + L:>9s}")
    for a, h, f, tf in zip(tab.crank_angle_deg, tab.position_m, tab.position_fraction,
                           tab.torque_factor_m, strict=True):
        print(f"{a:10.2f} {conv(h):11.4f} {f:9.4f} {conv(tf):9.4f}")
    return 0


class Number:
    """An argparse ``type`` that knows its option's allowed range: build it with
    :func:`int_in` or :func:`float_in`.  The range check of the option is this one (no second
    check in the command); :class:`_Parser` gives it the option's name, so that text that is
    not such a number, or a number outside the range, is one line naming the option, the
    value and the range: ``--cycles = 'abc' is not an integer in the allowed range [1, 10000]``.
    """

    def __init__(self, integer: bool, lo=None, hi=None, unit: str = "", *,
                 lo_open: bool = False, hi_open: bool = False, or_inf: bool = False,
                 name: str = "value", choices=None, dimension: str | None = None):
        self.integer, self.lo, self.hi, self.unit = integer, lo, hi, unit
        self.lo_open, self.hi_open, self.or_inf = lo_open, hi_open, or_inf
        self.name, self.choices, self.dimension = name, choices, dimension
        self.__name__ = "integer" if integer else "number"  # argparse's fallback wording

    def named(self, name: str, choices=None) -> Number:
        """This range for option ``name`` (with ``choices``, their list is the message)."""
        return Number(self.integer, self.lo, self.hi, self.unit, lo_open=self.lo_open,
                      hi_open=self.hi_open, or_inf=self.or_inf, name=name, choices=choices,
                      dimension=self.dimension)

    @property
    def allowed(self) -> str:
        """The allowed range as the messages write it, e.g. ``[1, 10000]``."""
        from rodpump.errors import allowed_range

        return allowed_range(self.lo, self.hi, unit=self.unit, lo_open=self.lo_open,
                             hi_open=self.hi_open)

    def __call__(self, text: str):
        from rodpump.errors import check_int, check_range, not_in_range

        try:
            if self.choices is not None:
                try:
                    return (int if self.integer else float)(text)
                except ValueError:
                    raise ParameterError(f"{self.name} = {text!r} is not one of "
                                         f"{', '.join(map(str, self.choices))}") from None
            if self.integer:
                try:
                    value = int(text)
                except ValueError:
                    value = text  # check_int refuses it, naming the range
                return check_int(self.name, value, self.lo, self.hi)
            if self.dimension is not None:
                value = read_quantity(self.name, text, self.dimension, self.allowed)
            else:
                try:
                    value = float(text)
                except ValueError:
                    raise not_in_range(self.name, text, "a number", self.allowed) from None
            if self.or_inf and value == math.inf:
                return value
            return check_range(self.name, value, self.lo, self.hi, unit=self.unit,
                               lo_open=self.lo_open, hi_open=self.hi_open)
        except ParameterError as e:
            raise argparse.ArgumentTypeError(f"{e}{' or inf' if self.or_inf else ''}") from None


def int_in(lo: int | None, hi: int | None) -> Number:
    """argparse ``type=`` of an integer option in [lo, hi] (``None``: unbounded side)."""
    return Number(True, lo, hi)


def float_in(lo: float | None, hi: float | None, unit: str = "", *, lo_open: bool = False,
             hi_open: bool = False, or_inf: bool = False) -> Number:
    """argparse ``type=`` of a real-number option in [lo, hi] ``unit`` (finite; ``None``:
    unbounded side; ``lo_open``/``hi_open``: the bound itself is excluded; ``or_inf``: also
    ``inf``)."""
    return Number(False, lo, hi, unit, lo_open=lo_open, hi_open=hi_open, or_inf=or_inf)


def quantity_in(lo: float | None, hi: float | None, dimension: str, *, lo_open: bool = False,
                hi_open: bool = False) -> Number:
    """argparse ``type=`` of a quantity option: a number in SI ``dimension`` (``"Nm"``,
    ``"m"``, ...) or a ``'<number> <unit>'`` string (``'456 kin-lb'``), read by
    :func:`rodpump.units.parse_quantity`; the value in SI in [lo, hi] ``dimension``."""
    return Number(False, lo, hi, dimension, lo_open=lo_open, hi_open=hi_open,
                  dimension=dimension)


def read_quantity(name: str, text: str, dimension: str, allowed: str) -> float:
    """``text`` in SI ``dimension``; text that is neither a number nor a quantity names
    ``allowed`` (a wrong or unknown unit keeps parse_quantity's message, which lists the
    units)."""
    from rodpump.errors import not_in_range
    from rodpump.units import parse_quantity

    try:
        return parse_quantity(text, name, dimension)
    except ParameterError as e:
        if "is not a finite number" in str(e):
            raise not_in_range(name, text, "a finite number", allowed) from None
        if "is not a number" in str(e):
            raise not_in_range(name, text, "a number or a '<number> <unit>' string",
                               allowed) from None
        raise


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``rodpump: error: ...``, exit 2), like the rest.

    Every number option states its range (``type=int_in(lo, hi)`` / ``float_in(lo, hi,
    unit)``): a bare ``type=int`` or ``type=float`` is refused when the parser is built."""

    def add_argument(self, *args, **kwargs):
        t = kwargs.get("type")
        if t is int or t is float:
            raise TypeError(f"{args[0] if args else kwargs.get('dest')}: give the allowed range "
                            f"with type=int_in(lo, hi) or float_in(lo, hi, unit) "
                            f"(rodpump.cli), not type={t.__name__}")
        if isinstance(t, Number):
            longs = [a for a in args if a.startswith("--")]
            name = max(longs, key=len) if longs else (kwargs.get("metavar") or
                                                      kwargs.get("dest") or args[0])
            kwargs["type"] = t.named(name, kwargs.get("choices"))
        return super().add_argument(*args, **kwargs)

    def parse_args(self, args=None, namespace=None):
        """argparse's, with arguments it does not know named by the command they were given
        to (``rodpump states: error: unrecognized arguments: extra (see rodpump states
        --help)``), not by the top-level parser."""
        ns, extra = self.parse_known_args(args, namespace)
        if extra:
            leaf = self
            while True:
                sub = next((a for a in leaf._actions
                            if isinstance(a, argparse._SubParsersAction)), None)
                name = getattr(ns, sub.dest, None) if sub is not None else None
                if name not in (sub.choices if sub is not None else {}):
                    break
                leaf = sub.choices[name]
            leaf.error(f"unrecognized arguments: {' '.join(extra)}")
        return ns

    def error(self, message):
        # a missing command is named by its choices, not by the internal dest ("fleet_cmd")
        for a in self._actions:
            if (isinstance(a, argparse._SubParsersAction) and a.dest
                    and message == f"the following arguments are required: {a.dest}"):
                message = f"a command is required: one of {', '.join(a.choices)}"
            elif (isinstance(a, argparse._SubParsersAction) and a.dest
                  and message.startswith(f"argument {a.dest}: invalid choice: ")):
                given = message.removeprefix(f"argument {a.dest}: invalid choice: ").split(" (")[0]
                message = f"{given} is not a command: one of {', '.join(a.choices)}"
        # a bad choice in the words of the other refusals: "--shape = 'Sine' is not one of
        # sine, square, ...", not argparse's "argument --shape: invalid choice: ..."
        import re

        m = re.match(r"^argument (\S+): invalid choice: (.*) \(choose from (.*)\)$", message)
        if m and m.group(1).startswith("-"):
            name = max(m.group(1).split("/"), key=len)
            choices = ", ".join(c.strip().strip("'") for c in m.group(3).split(", "))
            message = f"{name} = {m.group(2)} is not one of {choices}"
        # a Number's message names the option itself: not "argument --x: --x = ..."
        head, _, rest = message.partition(": ")
        if head.startswith("argument ") and any(rest.startswith(f"{n} = ")
                                                for n in head[len("argument "):].split("/")):
            message = rest
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def script_parser(description: str | None = None) -> argparse.ArgumentParser:
    """The parser of a ``bench/`` or ``scripts/`` entry point: the commands' one-line errors
    (exit 2) and their rule that every number option states its range (:func:`int_in`,
    :func:`float_in`).  Run its ``main`` with :func:`run_script`."""
    return _Parser(description=description)


def run_script(main, argv: list[str] | None = None) -> int:
    """Exit status of a ``bench/`` or ``scripts/`` entry point ``main(argv)``: a
    :class:`ParameterError` (bad input found after parsing: a missing or unreadable file, a
    value the library refuses) is one line ``PROG: error: ...`` and status 2, as for the
    commands, not a traceback."""
    import os

    prog = os.path.basename(sys.argv[0]) or "script"
    try:
        return (main() if argv is None else main(argv)) or 0
    except ParameterError as e:
        print(f"{prog}: error: {_one_line(e)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130


def build_parser() -> argparse.ArgumentParser:
    from rodpump import __version__

    ap = _Parser(prog="rodpump", description="Simulate, diagnose and optimise sucker-rod "
                 "pumping wells (beam pumps): `rodpump COMMAND --help` for each command; "
                 "docs in README.md and docs/.")
    ap.add_argument("--version", action="version", version=f"rodpump {__version__}")
    sub = ap.add_subparsers(dest="cmd", required=True)

    def well_args(sp):
        sp.add_argument("--preset", help="built-in preset (default seed-default; see `rodpump presets`)")
        sp.add_argument("--params", metavar="FILE.toml", help="parameter file (merged over the preset)")
        sp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help='override, e.g. --set "pump.plunger_diameter_m=1.75 in"')

    sp = sub.add_parser("simulate", help="simulate a well to periodic steady state")
    well_args(sp)
    sp.add_argument("--cycles", type=int_in(1, 10000),
                    help="run exactly N cycles (default: until periodic)")
    sp.add_argument("--state", metavar="NAME[:SEVERITY][+...]",
                    help="working state(s), e.g. gas_interference:0.6+travelling_valve_leak "
                         "(see `rodpump states`)")
    sp.add_argument("--out", required=True, help="output folder")
    sp.add_argument("--plot", action="store_true", help="also write PNG figures")
    sp.add_argument("--quiet", action="store_true", help="no progress lines")
    sp.add_argument("--units", choices=("si", "field"), default="si",
                    help="units of the console summary and the figures; field also writes "
                         "card_field.csv and timeseries_field.csv (in, ft, lb, in-lb, psi, bbl/d) "
                         "beside the SI files")
    sp.set_defaults(func=_cmd_simulate)

    sp = sub.add_parser("presets", help="list the built-in presets")
    sp.set_defaults(func=_cmd_presets)

    sp = sub.add_parser("unit-table", help="crank angle, polished rod position and torque factor "
                        "(and which way the unit turns)")
    well_args(sp)
    sp.add_argument("--points", type=int_in(3, 100000), default=37,
                    help="rows over one revolution (default 37)")
    sp.add_argument("--units", choices=("si", "field"), default="si",
                    help="printed lengths in m (si) or inches (field); the CSV is always SI")
    sp.add_argument("--out", help="write CSV here instead of printing")
    sp.set_defaults(func=_cmd_unit_table)

    # Each capability registers its own subcommands: a module ``rodpump.<cap>.cli`` with
    # ``add_commands(sub, well_args)`` that adds parsers whose ``func(args) -> int`` may raise
    # ParameterError (exit 2) or SimulationError (exit 3) like the commands above.
    import importlib
    import importlib.util

    for mod in CAPABILITY_CLIS:
        if importlib.util.find_spec(mod.rsplit(".", 1)[0]) is None:
            continue  # capability package not present in this build
        importlib.import_module(mod).add_commands(sub, well_args)
    return ap


def leaf_commands(parser: argparse.ArgumentParser | None = None) -> list:
    """``(path, parser)`` of every command that runs (``["fleet", "alarms"]``, ...), walked
    from ``parser`` (default :func:`build_parser`): what the tests of every command iterate."""
    out = []

    def walk(p, path):
        subs = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs:
            out.append((path, p))
        for a in subs:
            for name, sp in a.choices.items():
                walk(sp, path + [name])

    walk(build_parser() if parser is None else parser, [])
    return out


#: capability command modules, in the order their commands appear in ``rodpump --help``
CAPABILITY_CLIS = (
    "rodpump.states.cli",
    "rodpump.dataset.cli",
    "rodpump.diagnosis.cli",
    "rodpump.analysis.cli",
    "rodpump.energy.cli",
    "rodpump.emulation.cli",
    "rodpump.fleet.cli",
    "rodpump.app.cli",
)


def run_command(args) -> int:
    """Run a parsed command; one that writes a result folder (its parser sets
    ``out_folder`` to the name of its folder option) runs inside
    :func:`rodpump.io.output_folder`, the output-folder policy of every command."""
    for dest, absent in (("state", "the normal well"), ("states", "every state")):
        v = getattr(args, dest, None)
        if isinstance(v, str) and not any(s.strip() for s in v.split(",")):
            raise ParameterError(f"--{dest} = {v!r} names no state: give working states (see "
                                 f"`rodpump states`) or leave --{dest} out for {absent}")
    name = getattr(args, "out_folder", None)
    path = getattr(args, name, None) if name else None
    if path is None:
        return args.func(args)
    from rodpump.io import output_folder

    opt = "--" + name.replace("_", "-")
    check_out_path(opt, path, folder=True)
    say_if_link(opt, path)
    try:
        with output_folder(path, opt):
            return args.func(args)
    except OSError as e:
        raise os_error_line(opt, path, e) from None


def _one_line(e: Exception) -> str:
    """The message on one line, also when it echoes input that holds line breaks."""
    return str(e).replace("\r", "\\r").replace("\n", "\\n")


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:
        if not e.code:  # --help, --version
            raise
        return e.code  # bad input: the parser printed its one line (a range is checked there)
    try:
        return run_command(args)
    except ParameterError as e:
        print(f"rodpump: error: {_one_line(e)}", file=sys.stderr)
        return 2
    except SimulationError as e:
        print(f"rodpump: simulation failed: {_one_line(e)}", file=sys.stderr)
        return 3
    except BrokenPipeError:  # output piped into `head` and closed: not an error
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as e:
        print(f"rodpump: error: {e.strerror or type(e).__name__}"
              f"{': ' + str(e.filename) if e.filename else ''}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("rodpump: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print("rodpump: simulation failed: out of memory (reduce rods.n_elements, the number of "
              "cycles or raise simulation.output_dt_s)", file=sys.stderr)
        return 3
    except Exception as e:  # a bug: one line, the traceback only on request
        import os

        if os.environ.get("RODPUMP_DEBUG"):
            raise
        print(f"rodpump: internal error: {type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}"
              f" (a bug in rodpump; rerun with RODPUMP_DEBUG=1 for the traceback and report it)",
              file=sys.stderr)
        return 1


if __name__ == "__main__":
    # ``python -m rodpump.cli``: run the package's module, not this __main__ copy of it (the
    # subcommands build their options with rodpump.cli's types, which this copy would not
    # recognise as its own)
    from rodpump.cli import main as _main

    sys.exit(_main())
