"""The command line starts cheaply: what a command does not use is not imported.

``suspopt --help``, a command's ``--help`` and a command line argparse refuses (exit 2) read
no JAX, pandas, scipy, cvxpy, matplotlib or pyarrow (~2 s of CPU a process); a speed plan
reads no pandas, matplotlib or scipy.optimize; importing the package or one optimiser
module loads nothing it does not need.  Each case is one fresh interpreter listing
``sys.modules`` at exit (the same ``suspopt.cli.main`` the console script runs).
"""

import json
import os
import subprocess
import sys

import pytest

#: top-level packages a cheap start must not import
HEAVY = ("jax", "jaxlib", "pandas", "scipy", "cvxpy", "matplotlib", "pyarrow", "dask", "xarray")

#: runs ``suspopt ARGV`` in this interpreter and prints, at exit (SystemExit of --help
#: included), the exit code and the imported modules as one JSON line on stderr
PROBE = """
import atexit, json, sys
code = [None]
def report():
    print("MODULES" + json.dumps({"code": code[0], "modules": sorted(sys.modules)}),
          file=sys.stderr)
atexit.register(report)
from suspopt.cli import main
try:
    code[0] = main(sys.argv[1:])
except SystemExit as exc:
    code[0] = exc.code
"""


def _modules(*argv, code=PROBE):
    env = dict(os.environ)               # the run's compilation cache (conftest), if any,
    env.setdefault("SUSPOPT_COMPILE_CACHE", "0")   # never the user's own
    r = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True,
                       env=env, timeout=300)
    line = r.stderr.rsplit("MODULES", 1)
    assert len(line) == 2, r.stderr
    doc = json.loads(line[1])
    return doc["code"], r.stdout, set(doc["modules"])


def _heavy(modules) -> list[str]:
    return sorted({m.split(".")[0] for m in modules} & set(HEAVY))


@pytest.mark.parametrize("argv, expect", [
    (("--help",), 0),
    (("trips", "--help"), 0),
    (("pareto", "--help"), 0),
    (("damping", "--speed", "80"), 2),       # argparse refuses (no abbreviation)
    (("no-such-command",), 2),
])
def test_help_and_refused_command_lines_import_nothing_heavy(argv, expect):
    code, out, modules = _modules(*argv)
    assert code == expect
    assert _heavy(modules) == [], (argv, _heavy(modules))
    if argv == ("--help",):  # the full parser was built: every command's help is there
        assert all(c in out for c in ("report", "modes", "damping", "pareto", "codesign"))


def test_a_speed_plan_imports_no_pandas_matplotlib_or_scipy_optimize():
    code, out, modules = _modules("trips", "--speeds-kmh", "100,80,20", "--json")
    assert code == 0 and json.loads(out)["trips_per_day"] > 0
    tops = {m.split(".")[0] for m in modules}
    assert "jax" in tops                   # it computes (the probe sees real work)
    assert not tops & {"pandas", "matplotlib", "pyarrow", "dask", "xarray"}, tops
    assert "scipy.optimize" not in modules


def test_package_and_reference_study_imports_are_light():
    code = ("import sys, json, suspopt, suspopt.optimise.reference_study, "
            "suspopt.optimise.registry\n"
            "print('MODULES' + json.dumps({'code': 0, 'modules': sorted(sys.modules)}), "
            "file=sys.stderr)")
    _, _, modules = _modules(code=code)
    assert _heavy(modules) == [], _heavy(modules)
    assert "suspopt.optimise.damping" not in modules


def test_optimal_damping_registry_is_complete_without_the_package_import():
    """The optimise package imports nothing itself: the registry of optimal_damping loads
    the generic path (optimise/design.py) on its first look-up, so a LinearModel that only
    ``suspopt.optimise.damping`` was imported for is still dispatched."""
    code = ("import sys\n"
            "from suspopt.optimise.damping import OPTIMAL_DAMPING\n"
            "import suspopt as so\n"
            "impl = OPTIMAL_DAMPING(so.reference_car().half_car())\n"
            "print('MODULES{\"code\": 0, \"modules\": [\"' + impl.__module__ + '\"]}', "
            "file=sys.stderr)")
    _, _, modules = _modules(code=code)
    assert modules == {"suspopt.optimise.design"}
