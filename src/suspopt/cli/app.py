"""The ``suspopt`` command line (thin: parse, call the library, print or write).

Conventions for every subcommand:

* ``--json`` prints one JSON document on stdout and nothing else there, on failure too:
  ``{"error": "<the message>", "exit_code": N}`` (and ``"best"``, the lowest value any
  plan reaches, when a limit cannot be met and that value is known), while stderr
  keeps its one ``suspopt: error:`` line; in a plan's ``limits`` only the limits that
  are set appear (an unset limit is absent, never ``null``);
* ``--vehicle FILE.toml`` / ``--route FILE.toml`` replace the embedded reference data;
* number options take a list ``a,b,c`` or an inclusive range ``A:B:N`` (N evenly
  spaced values), negative numbers included (``--speeds-kmh -5,110,110`` is read as
  the option's value and refused by its check); speeds a person types are km/h;
* ``--out`` targets are checked before anything is computed, written atomically, and a
  failed or interrupted run leaves no partial file and no folder it created;
* an ``--out`` folder (the report, a ``--scheduler`` sweep's dataset) replaces an
  existing folder only when it is empty or suspopt wrote it (its ``.suspopt`` marker
  lists everything in it); any other folder, a link or a plain file is refused, exit 2;
* exit codes: 0 success, 2 bad input (a file that cannot be written included), 3 a
  limit no plan can meet, 130 / 143 / 129 interrupted by Ctrl-C / SIGTERM / SIGHUP;
  every failure is one line on stderr starting with ``suspopt: error:`` (``--debug``,
  before or after the command, shows the traceback);
* the package's own warnings (:class:`~suspopt.errors.SuspoptWarning`, e.g. an infinite
  mean square of an undamped design) are shown once each, as one line
  ``suspopt: warning: ...`` on stderr after a successful run (a failed run prints only
  its error line); numpy's floating-point RuntimeWarnings are not shown (``--debug``
  shows them).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import math
import os
import re
import sys
import textwrap
import warnings

from .. import __version__
from ..errors import InfeasibleError, SuspoptError, SuspoptWarning, shorten
from ..io.signals import Interrupted, interrupts_raise, raise_pending, stop_raising
from .compile_cache import cache_failure, enable_compile_cache, forget_kernel, is_own_folder

__all__ = ["main", "parse_numbers", "parse_positive", "load_vehicle", "load_route",
           "add_common_arguments", "build_parser", "check_output_file", "check_output_folder",
           "CliError", "COMMANDS", "MAX_MESSAGE", "MODELS", "HALF_CAR_COMMANDS",
           "vehicle_model", "FULL_CAR_COMMANDS", "FULL_CAR_KEYS", "vehicle_full_car"]

#: subcommand name -> module under suspopt.cli.commands (every one must import)
COMMANDS = ("report", "modes", "damping", "sweep", "pareto", "trips", "codesign", "measure")

#: Values of ``--model``: the quarter-car corners (the default), the pitch-plane half car or
#: the full car (roll, four wheels on two tracks, the seat's x, y, z axes).
MODELS = ("quarter-car", "half-car", "full-car")

#: Commands that compute the full car (``--model full-car`` or a vehicle file with
#: ``roll_inertia`` / ``front_track`` / ``rear_track``); the others refuse it.
FULL_CAR_COMMANDS = ("modes", "trips", "sweep", "pareto", "codesign", "damping")

#: The full car's data the reference car lacks: key -> (option, unit, typical values and
#: their source; models/full_car.py's docstring).
FULL_CAR_KEYS = {
    "roll_inertia": ("--roll-inertia", "kg m^2", "300-800 for 1000-2000 kg cars (Heydinger "
                     "et al., SAE 1999-01-1336)"),
    "front_track": ("--front-track", "m", "1.4-1.7 for passenger cars"),
    "rear_track": ("--rear-track", "m", "1.4-1.7 for passenger cars"),
}

#: Commands that compute the half car (``--model half-car`` or a vehicle file with
#: ``pitch_inertia`` / ``[vehicle.seat]``; the report: its half-car section with the file's
#: seat and inertia, the quarter-car sections on its corners); the others refuse it.
HALF_CAR_COMMANDS = ("modes", "sweep", "pareto", "trips", "codesign", "report")

#: Longest error line printed [characters]; longer messages are cut with a marker.
MAX_MESSAGE = 600

#: What a negative number (list or range) given as an option's value looks like.
_NEGATIVE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)
_NUMPY_REPR = re.compile(r"\bnp\.(?:float|int|uint|bool_|str_)\w*\(([^()]*)\)")
#: bytes a parsed value costs while being built (a Python float in a list and an array)
_BYTES_PER_VALUE = 40


class CliError(SuspoptError):
    """Bad command-line input (exit code 2)."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and raise instead of exiting, and which
    takes no abbreviation of an option (``--speed 80`` is refused, never read as
    ``--speed-kmh 80``)."""

    def __init__(self, *args, **kwargs):
        kwargs["allow_abbrev"] = False
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):  # noqa: D401 - argparse API
        command = self.prog.removeprefix("suspopt").strip()  # "suspopt: error:" says the rest
        raise CliError(f"{command}: {message}" if command else message)


def _range_values(s: str, name: str) -> list[float]:
    parts = s.split(":")
    if len(parts) != 3:
        raise CliError(f"{name} = {shorten(s)!r}: a range is A:B:N (start, stop, count)")
    try:
        a, b = float(parts[0]), float(parts[1])
        n = int(parts[2])
    except ValueError:
        raise CliError(f"{name} = {shorten(s)!r}: a range is A:B:N with numbers A, B and a "
                       "whole count N") from None
    if n < 1:
        raise CliError(f"{name} = {shorten(s)!r}: the count N must be >= 1")
    if n == 1 and a != b:
        raise CliError(f"{name} = {shorten(s)!r}: N = 1 needs A = B")
    from ..budget import check_memory

    check_memory(n * _BYTES_PER_VALUE, f"{name} = {shorten(s)!r} ({n:,} values)",
                 "give fewer values")
    if n == 1:
        return [a]
    import numpy as np

    # a + (b - a) * i / (n - 1), evaluated as the same IEEE operations in the same order
    return (a + (b - a) * np.arange(n, dtype=float) / (n - 1)).tolist()


def parse_numbers(text: str, name: str = "value") -> list[float]:
    """Parse ``a,b,c`` or the inclusive range ``A:B:N`` (N evenly spaced values).

    The count of a range is checked against the memory budget
    (:func:`suspopt.budget.check_memory`) before any value is made.

    Raises
    ------
    CliError
        On bad syntax or non-finite values, naming the option (the value echoed
        shortened).
    ResourceLimitError
        A range of more values than the memory budget allows.
    """
    s = str(text).strip()
    if not s:
        raise CliError(f"{name}: empty value; give a,b,c or A:B:N")
    if ":" in s:
        vals = _range_values(s, name)
    else:
        try:
            vals = [float(p) for p in s.split(",")]
        except ValueError:
            raise CliError(f"{name} = {shorten(s)!r}: not a number list; give a,b,c or "
                           "A:B:N") from None
    if not all(math.isfinite(v) for v in vals):
        raise CliError(f"{name} = {shorten(s)!r}: values must be finite")
    return vals


def parse_positive(text: str, name: str) -> list[float]:
    """:func:`parse_numbers`, each value > 0."""
    vals = parse_numbers(text, name)
    bad = [v for v in vals if v <= 0]
    if bad:
        raise CliError(f"{name} = {bad[0]!r} is not allowed; it must be > 0")
    return vals


def add_common_arguments(p: argparse.ArgumentParser, route: bool = False,
                         track_values: bool = False) -> None:
    """Add ``--json``, ``--vehicle``, ``--debug`` (and ``--route``) to a subcommand;
    ``track_values``: the track widths take a,b,c or A:B:N (text; the sweep's axes)."""
    p.add_argument("--json", action="store_true",
                   help="print one JSON document on stdout and nothing else")
    p.add_argument("--vehicle", metavar="FILE.toml",
                   help="vehicle file replacing the embedded reference car (keys as in "
                        "reference_car.toml: masses [kg], stiffness [N/m], damping [Ns/m])")
    if route:
        p.add_argument("--route", metavar="FILE",
                       help="route file replacing the embedded reference route: TOML "
                            "(length_km [km], speed_limit_kmh [km/h], driving_hours [h]) or "
                            "a table of segments (.csv, .parquet, .geojson; Route.from_table)")
    p.add_argument("--model", choices=MODELS, default=None,
                   help="quarter-car (the front and rear corners), half-car (pitch plane, "
                        "wheelbase delay, seat) or full-car (roll, two road tracks, seat x/y/z; "
                        f"{', '.join(FULL_CAR_COMMANDS)} only); default: full-car when the "
                        "vehicle file gives roll_inertia or a track width, half-car when it "
                        "gives pitch_inertia or a [vehicle.seat] table, else quarter-car")
    for key, (option, unit, typical) in FULL_CAR_KEYS.items():
        values = track_values and key.endswith("_track")
        p.add_argument(option, type=None if values else float, default=None,
                       metavar="VALUES" if values else unit.replace(" ", "").upper(),
                       help=f"the full car's {key.replace('_', ' ')} [{unit}] (replaces the "
                            f"vehicle file's vehicle.{key}; no default: typical {typical})"
                            + ("; a,b,c or A:B:N: several values are a sweep axis"
                               if values else ""))
    p.add_argument("--debug", action="store_true", help="show a traceback on error")


def _file_option(args, option: str):
    """The path given to ``--option``, None when not given; an empty name is refused."""
    path = getattr(args, option, None)
    if path is not None and not str(path).strip():
        raise CliError(f"--{option}: empty file name; give a TOML file, or leave the option "
                       "out for the embedded reference data")
    return path


def _refuse_half_car(command: str, why: str) -> None:
    raise CliError(f"{command} {why}: not yet available for the half car (only "
                   f"{', '.join(HALF_CAR_COMMANDS)} is); give --model quarter-car for the "
                   "quarter-car corners")


def load_vehicle(args):
    """The vehicle named by ``--vehicle`` or the embedded reference car.

    A command outside :data:`HALF_CAR_COMMANDS` refuses a vehicle file with
    half-car data (``pitch_inertia``, ``[vehicle.seat]``) unless ``--model
    quarter-car`` is given (:class:`CliError`, exit 2).
    """
    from ..models.vehicle import Vehicle, reference_car

    path = _file_option(args, "vehicle")
    car = reference_car() if path is None else Vehicle.from_toml(path)
    command = getattr(args, "command", None)
    if (command is not None and command not in HALF_CAR_COMMANDS
            and vehicle_model(args, car) == "half-car"):
        _refuse_half_car(command, f"--vehicle {path} (pitch_inertia or [vehicle.seat]: a "
                                  "half car)")
    if (command is not None and command not in FULL_CAR_COMMANDS
            and vehicle_model(args, car) == "full-car"):
        _refuse_full_car(command, f"--vehicle {path} (roll_inertia or a track width: a full "
                                  "car)")
    return car


def _refuse_full_car(command: str, why: str) -> None:
    raise CliError(f"{command} {why}: not yet available for the full car (only "
                   f"{', '.join(FULL_CAR_COMMANDS)} is); give --model half-car or quarter-car")


def _full_car_data(vehicle) -> bool:
    return any(getattr(vehicle, k, None) is not None for k in FULL_CAR_KEYS)


def vehicle_model(args, vehicle) -> str:
    """"quarter-car", "half-car" or "full-car": ``--model`` if given, else "full-car" when
    the vehicle (or an option) gives full-car data (roll_inertia, a track width), else
    "half-car" when it has half-car data
    (:attr:`suspopt.models.vehicle.Vehicle.has_half_car_data`)."""
    model = getattr(args, "model", None)
    if model is not None:
        return model
    if _full_car_data(vehicle) or any(getattr(args, k, None) is not None for k in FULL_CAR_KEYS):
        return "full-car"
    return "half-car" if vehicle.has_half_car_data else "quarter-car"


def vehicle_full_car(args, vehicle):
    """The :class:`~suspopt.models.full_car.FullCar` of ``vehicle`` with the options'
    roll inertia and track widths replacing its own; a missing one is a CliError naming
    every missing key and its option (no default: the result must state its inputs)."""
    given = {k: getattr(args, k, None) for k in FULL_CAR_KEYS}
    data = {k: getattr(vehicle, k, None) if v is None else v for k, v in given.items()}
    missing = [k for k, v in data.items() if v is None]
    if missing:
        raise CliError("the full car needs " + ", ".join(
            f"{k} [{FULL_CAR_KEYS[k][1]}] (vehicle.{k} or {FULL_CAR_KEYS[k][0]}; typical "
            f"{FULL_CAR_KEYS[k][2]})" for k in missing) + "; the vehicle states none of them")
    return vehicle.full_car(**data)


def load_route(args):
    """The route named by ``--route`` or the embedded reference route."""
    from ..trips import Route, reference_route

    path = _file_option(args, "route")
    if path is None:
        return reference_route()
    if str(path).lower().endswith((".csv", ".parquet", ".geojson")):
        return Route.from_table(path)  # a table of segments (trips/route_table.py)
    return Route.from_toml(path)


def check_output_file(path) -> None:
    """Refuse an ``--out`` file target before anything is computed (see
    :func:`suspopt.io.atomic.check_target`); the message names ``--out``."""
    from ..io.atomic import check_target
    from ..io.tables import table_refusal

    try:
        check_target(path, folder=False)
    except SuspoptError as exc:
        raise CliError(f"--out {exc}") from None
    why = table_refusal(path)  # a file is replaced only when suspopt wrote it
    if why is not None:
        raise CliError(f"--out {why}")


def check_output_folder(path) -> None:
    """Refuse an ``--out`` folder target before anything is computed: a file, a link, or
    a folder that is neither empty nor one the package wrote (see
    :func:`suspopt.io.atomic.folder_refusal`); the message names ``--out``."""
    from ..io.atomic import check_target

    try:
        check_target(path, folder=True)
    except SuspoptError as exc:
        raise CliError(f"--out {exc}") from None


def _commands(names=COMMANDS):
    for name in names:
        yield name, importlib.import_module(f"suspopt.cli.commands.{name}")


def _command_named(argv) -> str | None:
    """The command a command line runs when it names one right away (after ``--debug``
    only), else ``None`` (``--help``, ``--version``, no command or an unknown one)."""
    i = 0
    while i < len(argv) and argv[i] == "--debug":
        i += 1
    return argv[i] if i < len(argv) and argv[i] in COMMANDS else None


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The full argument parser: every command of :data:`COMMANDS` (each must import);
    with ``command``, that command's only: the parser a run of it needs, without
    importing the other commands' modules (``damping`` and ``pareto`` import the
    optimisers, ~3 s of a ``suspopt measure``'s start)."""
    parser = _Parser(prog="suspopt",
                     description="Quarter-car ride comfort, road grip and ISO 2631-1 trip "
                                 "planning on the reference car and route (or your own).",
                     epilog="example:\n  suspopt trips --vdv-limit 21\n  suspopt COMMAND "
                            "--help   (each command's options and an example)")
    parser.add_argument("--version", action="version", version=f"suspopt {__version__}")
    parser.add_argument("--debug", action="store_true", dest="debug_global",
                        help="show a traceback on error (also after the command)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, module in _commands(COMMANDS if command is None else (command,)):
        p = sub.add_parser(name, help=module.HELP, description=textwrap.fill(module.HELP, 79),
                           epilog=f"example:\n  {module.EXAMPLE}")
        module.add_arguments(p)
        p.set_defaults(_run=module.run, _out_kind=getattr(module, "out_kind",
                                                         getattr(module, "OUT_KIND", "file")))
    return parser


def _value_options(parser) -> set[str]:
    """Every option string, of the parser and its subcommands, that takes a value."""
    found = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                found |= _value_options(sub)
        elif action.option_strings and action.nargs != 0:
            found.update(action.option_strings)
    return found


def _join_negative_values(argv: list[str], parser) -> list[str]:
    """``--opt -5,110`` -> ``--opt=-5,110`` so that argparse reads it as the value."""
    takes_value = _value_options(parser)
    out, i = [], 0
    while i < len(argv):
        tok = argv[i]
        if (tok in takes_value and i + 1 < len(argv) and _NEGATIVE.match(argv[i + 1])):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
        else:
            out.append(tok)
            i += 1
    return out


def one_line(message) -> str:
    """An error message as one line: line breaks joined, numpy reprs plain, length capped."""
    text = " ".join(str(message).splitlines())
    text = _NUMPY_REPR.sub(r"\1", text)
    if len(text) > MAX_MESSAGE:
        text = text[: MAX_MESSAGE - 25].rstrip() + " ... (message shortened)"
    return text


def _error(message) -> None:
    with contextlib.suppress(OSError, ValueError):
        print(f"suspopt: error: {one_line(message)}", file=sys.stderr, flush=True)


def _silence_stdout() -> None:
    """After a failed write to stdout: point it at /dev/null so exit does not fail again."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


@contextlib.contextmanager
def _safe_text_streams():
    """stdout/stderr that never fail on characters their encoding lacks (backslash escapes)."""
    old = {}
    for name in ("stdout", "stderr"):
        stream = getattr(sys, name)
        with contextlib.suppress(AttributeError, ValueError, OSError):
            old[name] = (stream, stream.errors)
            stream.reconfigure(errors="backslashreplace")
    try:
        yield
    finally:
        for stream, errors in old.values():
            with contextlib.suppress(AttributeError, ValueError, OSError):
                stream.reconfigure(errors=errors)


def _set_limits_only(doc):
    """``doc`` with every ``limits`` mapping reduced to the limits that are set (no
    ``null`` for a limit not given)."""
    if isinstance(doc, dict):
        return {k: ({n: v for n, v in val.items() if v is not None}
                    if k == "limits" and isinstance(val, dict) else _set_limits_only(val))
                for k, val in doc.items()}
    if isinstance(doc, list):
        return [_set_limits_only(v) for v in doc]
    return doc


def _write_stdout(data, text, as_json: bool) -> None:
    from ..io.atomic import to_jsonable

    try:
        if as_json:
            doc = _set_limits_only(to_jsonable(data))
            sys.stdout.write(json.dumps(doc, indent=2, allow_nan=False) + "\n")
        elif text:
            sys.stdout.write(text.rstrip("\n") + "\n")
        sys.stdout.flush()
    except OSError as exc:
        _silence_stdout()
        raise CliError(f"cannot write to standard output: {exc.strerror or exc}") from None


def _run(argv: list[str]) -> int:
    command = _command_named(argv)
    parser = build_parser(command)
    try:
        args = parser.parse_args(_join_negative_values(argv, parser))
    except CliError:
        if command is None:
            raise
        # refused with one command known: parse again with all of them, so that the
        # message is the one the full parser gives (e.g. another command's option)
        parser = build_parser()
        args = parser.parse_args(_join_negative_values(argv, parser))
    if args.command is None:
        parser.print_help()
        return 0
    if getattr(args, "model", None) == "half-car" and args.command not in HALF_CAR_COMMANDS:
        _refuse_half_car(args.command, "--model half-car")
    if getattr(args, "model", None) == "full-car" and args.command not in FULL_CAR_COMMANDS:
        _refuse_full_car(args.command, "--model full-car")
    kind = args._out_kind(args) if callable(args._out_kind) else args._out_kind
    if getattr(args, "out", None) is not None and kind == "file":
        check_output_file(args.out)
    data, text = args._run(args)
    raise_pending()  # interrupted while the last modules were imported: print nothing
    _write_stdout(data, text, args.json)
    return 0


def _flag_given(argv, flag: str) -> bool:
    """``flag`` among the arguments (before a ``--``)."""
    return flag in argv[: argv.index("--")] if "--" in argv else flag in argv


def _debug_requested(argv) -> bool:
    return _flag_given(argv, "--debug")


class _Warnings:
    """The run's SuspoptWarnings, each message once, shown as one line each (after a
    successful run); numpy's floating-point RuntimeWarnings silenced unless ``debug``.
    JAX's warnings that an entry of the compile cache in ``cache`` (the folder, or None)
    cannot be read (a miss: the kernel is compiled anew) or written (one line, once) are
    the run's own; in the package's ``own`` folder the kernel's entries are deleted
    (:mod:`suspopt.cli.compile_cache`)."""

    def __init__(self, debug: bool, cache=None, own: bool = False):
        self.debug, self.lines, self.cache, self.own = debug, [], cache, own
        self._context = warnings.catch_warnings()

    def _cache_failure(self, failure) -> None:
        what, kernel, error = failure
        if self.own and self.cache is not None:     # an entry cut short: written anew
            forget_kernel(self.cache, kernel)
        if what == "read":                          # a miss: compiled anew, nothing to say
            return
        where = f" {self.cache}" if self.cache is not None else ""
        text = one_line(f"could not write to the compile cache{where} ({error or 'an error'}); "
                        "the results are the same, the kernels are compiled again next run")
        if text not in self.lines:
            self.lines.append(text)

    def __enter__(self):
        self._context.__enter__()
        if not self.debug:  # floating-point noise of a successful run is not for the user
            warnings.simplefilter("ignore", RuntimeWarning)
        warnings.filterwarnings("always", category=SuspoptWarning)
        # every one of JAX's compile-cache failures (not only the first of a kernel's text)
        warnings.filterwarnings("always", message="Error (reading|writing) persistent "
                                "compilation cache entry")
        shown = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None):
            failure = cache_failure(message)
            if failure is not None:
                return self._cache_failure(failure)
            if not issubclass(category, SuspoptWarning):
                return shown(message, category, filename, lineno, file, line)
            text = one_line(message)
            if text not in self.lines:
                self.lines.append(text)

        warnings.showwarning = show
        return self

    def __exit__(self, *exc):
        return self._context.__exit__(*exc)

    def print(self) -> None:
        for text in self.lines:
            with contextlib.suppress(OSError, ValueError):
                print(f"suspopt: warning: {text}", file=sys.stderr, flush=True)


def _fail(message, code: int, as_json: bool, best=None) -> int:
    """Report a failure: one line on stderr and, with ``--json``, one document on stdout."""
    _error(message)
    if as_json:
        doc = {"error": one_line(message), "exit_code": int(code)}
        if best is not None and math.isfinite(best):
            doc["best"] = float(best)
        with contextlib.suppress(OSError, ValueError):
            sys.stdout.write(json.dumps(doc, indent=2) + "\n")
            sys.stdout.flush()
    return code


def _exit_now(code: int) -> None:
    """End the process at once (after an interrupt, once every clean-up has run).

    Native libraries interrupted mid-work (XLA, the solvers) can crash while the
    interpreter shuts down; the run's files are already cleaned up and its line
    printed, so the process leaves without that shutdown.
    """
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    os._exit(code)


def main(argv=None) -> int:
    """Entry point of the ``suspopt`` command; returns the exit code.

    ``argv`` defaults to the process's own command line; then an interrupted run
    ends the process at once with its exit code (130 / 143) after cleaning up, and the
    process keeps the kernels it compiles for the next run
    (:mod:`suspopt.cli.compile_cache`).
    """
    own_process = argv is None
    argv = sys.argv[1:] if argv is None else [str(a) for a in argv]
    cache, own = None, False
    if own_process:  # before JAX is imported: the kernels compiled by earlier runs
        own = is_own_folder()              # the folder it trims and heals (asked first)
        cache = enable_compile_cache()
    debug, as_json = _debug_requested(argv), _flag_given(argv, "--json")
    # the handlers go in last, right before the try: an interrupt that arrives while the
    # streams and warnings are set up is then ignored, never a traceback
    with _safe_text_streams(), _Warnings(debug, cache, own) as shown, interrupts_raise():
        try:
            code = _run(argv)
            shown.print()
            return code
        except Interrupted as exc:
            stop_raising()
            code = _fail(f"interrupted ({exc.signal_name}); no partial output was left",
                         exc.exit_code, as_json)
            if own_process:
                _exit_now(code)
            return code
        except KeyboardInterrupt:
            stop_raising()
            _fail("interrupted; no partial output was left", 130, as_json)
            if own_process:
                _exit_now(130)
            return 130
        except CliError as exc:  # bad command line: never a traceback
            if debug and not str(exc).startswith("suspopt"):
                raise
            return _fail(exc, 2, as_json)
        except InfeasibleError as exc:
            if debug:
                raise
            return _fail(exc, 3, as_json, best=exc.best)
        except SuspoptError as exc:
            if debug:
                raise
            return _fail(exc, 2, as_json)
        except OSError as exc:
            if debug:
                raise
            where = f" ({exc.filename})" if exc.filename else ""
            return _fail(f"file error: {exc.strerror or exc}{where}; no partial output was "
                         "left", 2, as_json)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
