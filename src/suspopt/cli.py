"""The ``suspopt`` command line (thin: parse, call the library, print or write).

Conventions for every subcommand:

* ``--json`` prints one JSON document on stdout and nothing else there;
* ``--vehicle FILE.toml`` / ``--route FILE.toml`` replace the embedded reference data;
* number options take a list ``a,b,c`` or an inclusive range ``A:B:N`` (N evenly
  spaced values); speeds a person types are km/h;
* exit codes: 0 success, 2 bad input, 3 a limit no plan can meet; every failure is
  one line on stderr starting with ``suspopt: error:`` (``--debug`` shows the traceback).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import math
import sys

from . import __version__
from .errors import InfeasibleError, SuspoptError

__all__ = ["main", "parse_numbers", "load_vehicle", "load_route", "add_common_arguments",
           "CliError"]

#: subcommand name -> module under suspopt.commands (registered only if present)
COMMANDS = ("report", "modes", "damping", "sweep", "pareto", "trips", "codesign", "measure")


class CliError(SuspoptError):
    """Bad command-line input (exit code 2)."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and raise instead of exiting."""

    def error(self, message):  # noqa: D401 - argparse API
        raise CliError(f"{self.prog}: {message}")


def parse_numbers(text: str, name: str = "value") -> list[float]:
    """Parse ``a,b,c`` or the inclusive range ``A:B:N`` (N evenly spaced values).

    Raises
    ------
    CliError
        On bad syntax or non-finite values, naming the option.
    """
    s = str(text).strip()
    if not s:
        raise CliError(f"{name}: empty value; give a,b,c or A:B:N")
    if ":" in s:
        parts = s.split(":")
        if len(parts) != 3:
            raise CliError(f"{name} = {s!r}: a range is A:B:N (start, stop, count)")
        try:
            a, b = float(parts[0]), float(parts[1])
            n = int(parts[2])
        except ValueError:
            raise CliError(f"{name} = {s!r}: a range is A:B:N with numbers A, B and a whole "
                           "count N") from None
        if n < 1:
            raise CliError(f"{name} = {s!r}: the count N must be >= 1")
        if n == 1 and a != b:
            raise CliError(f"{name} = {s!r}: N = 1 needs A = B")
        vals = [a + (b - a) * i / (n - 1) for i in range(n)] if n > 1 else [a]
    else:
        try:
            vals = [float(p) for p in s.split(",")]
        except ValueError:
            raise CliError(f"{name} = {s!r}: not a number list; give a,b,c or A:B:N") from None
    if not all(math.isfinite(v) for v in vals):
        raise CliError(f"{name} = {s!r}: values must be finite")
    return vals


def parse_positive(text: str, name: str) -> list[float]:
    """:func:`parse_numbers`, each value > 0."""
    vals = parse_numbers(text, name)
    bad = [v for v in vals if v <= 0]
    if bad:
        raise CliError(f"{name} = {bad[0]!r} is not allowed; it must be > 0")
    return vals


def add_common_arguments(p: argparse.ArgumentParser, route: bool = False) -> None:
    """Add ``--json``, ``--vehicle``, ``--debug`` (and ``--route``) to a subcommand."""
    p.add_argument("--json", action="store_true",
                   help="print one JSON document on stdout and nothing else")
    p.add_argument("--vehicle", metavar="FILE.toml",
                   help="vehicle file replacing the embedded reference car (keys as in "
                        "reference_car.toml: masses [kg], stiffness [N/m], damping [Ns/m])")
    if route:
        p.add_argument("--route", metavar="FILE.toml",
                       help="route file replacing the embedded reference route (length_km "
                            "[km], speed_limit_kmh [km/h], driving_hours [h])")
    p.add_argument("--debug", action="store_true", help="show a traceback on error")


def load_vehicle(args):
    """The vehicle named by ``--vehicle`` or the embedded reference car."""
    from .vehicle import Vehicle, reference_car

    path = getattr(args, "vehicle", None)
    return Vehicle.from_toml(path) if path else reference_car()


def load_route(args):
    """The route named by ``--route`` or the embedded reference route."""
    from .trips import Route, reference_route

    path = getattr(args, "route", None)
    return Route.from_toml(path) if path else reference_route()


def to_jsonable(obj):
    """Convert numpy scalars/arrays and nested containers to JSON-ready Python."""
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _available_commands():
    for name in COMMANDS:
        if importlib.util.find_spec(f"suspopt.commands.{name}") is not None:
            yield name, importlib.import_module(f"suspopt.commands.{name}")


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser (subcommands found under suspopt.commands)."""
    parser = _Parser(prog="suspopt",
                     description="Quarter-car ride comfort, road grip and ISO 2631-1 trip "
                                 "planning on the reference car and route (or your own).")
    parser.add_argument("--version", action="version", version=f"suspopt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, module in _available_commands():
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv=None) -> int:
    """Entry point of the ``suspopt`` command; returns the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 0
        data, text = args._run(args)
        if args.json:
            sys.stdout.write(json.dumps(to_jsonable(data), indent=2, allow_nan=False) + "\n")
        elif text:
            sys.stdout.write(text.rstrip("\n") + "\n")
        return 0
    except InfeasibleError as exc:
        if debug:
            raise
        print(f"suspopt: error: {exc}", file=sys.stderr)
        return 3
    except SuspoptError as exc:
        if debug:
            raise
        print(f"suspopt: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("suspopt: error: interrupted; no partial output was left", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
