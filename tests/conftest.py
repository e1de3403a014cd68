import os
import shutil
import sys
import tempfile

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

settings.register_profile("suspopt", max_examples=30, deadline=None)
settings.load_profile("suspopt")


#: set by the run that chose the suite's compilation cache; "fresh" where that process made a
#: folder for this run only (and removes it at the end)
_CACHE_OWNER = "SUSPOPT_TESTS_JAX_CACHE_OWNER"
#: the variables that point JAX at the suite's compilation cache
_CACHE_VARS = ("JAX_COMPILATION_CACHE_DIR", "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS",
               "JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES")
#: the kept cache is trimmed to half this size (oldest entries first) when a run starts
#: above it [bytes]; a whole run writes ~25 MB of entries
_KEPT_CACHE_LIMIT = 2 * 2**30


def _kept_cache_folder() -> str:
    """``$XDG_CACHE_HOME/suspopt/tests-xla`` (default ``~/.cache/suspopt/tests-xla``): the
    suite's own folder, beside the command line's (:mod:`suspopt.cli.compile_cache`)."""
    from suspopt.cli.compile_cache import cache_base  # no JAX: os and pathlib only

    return str(cache_base() / "tests-xla")


def _suite_cache() -> tuple[str, str] | None:
    """(folder, kind) of the suite's compilation cache from ``SUSPOPT_TESTS_JAX_CACHE``:
    unset or ``1``: the kept folder (:func:`_kept_cache_folder`, kind "kept"); ``fresh``: a
    new folder for this run only (kind "fresh"); ``0``: none; anything else: that folder
    (kind "given")."""
    value = os.environ.get("SUSPOPT_TESTS_JAX_CACHE", "1").strip()
    if value == "0":
        return None
    if value == "fresh":
        return tempfile.mkdtemp(prefix="suspopt-tests-jax-"), "fresh"
    if value == "1":
        folder = _kept_cache_folder()
        os.makedirs(folder, exist_ok=True)
        from suspopt.cli.compile_cache import trim_cache  # no JAX: os and pathlib only

        trim_cache(folder, _KEPT_CACHE_LIMIT)
        return folder, "kept"
    os.makedirs(value, exist_ok=True)
    return value, "given"


def pytest_configure(config):
    """One persistent XLA compilation cache for the whole run: this process, the xdist
    workers (started after this hook, they inherit the environment) and the subprocesses
    the tests start (CLI entry point, the report, x64 policy, dask workers) share the
    compiled kernels instead of compiling the same shapes again in each process.  By
    default the folder is kept between runs (:func:`_kept_cache_folder`), so a later run
    loads what an earlier one compiled: the entries are keyed by the computation, its
    shapes, the JAX/XLA version and the machine, so a changed kernel is compiled again and
    the numbers are those of a fresh compile.  ``SUSPOPT_TESTS_JAX_CACHE=fresh`` runs cold
    (a new folder, removed at the end: the first run on a machine), ``=0`` without a cache
    (and without the command line's own, :mod:`suspopt.cli.compile_cache`), ``=FOLDER``
    with that folder; a cache the user set (``JAX_COMPILATION_CACHE_DIR``) is used as it
    is.  JAX reads these variables when it is imported.  The signal tests' subprocesses run
    without any (:func:`cold_env`): their work must outlast the signal."""
    if "JAX_COMPILATION_CACHE_DIR" in os.environ:
        return
    chosen = _suite_cache()
    if chosen is None:
        os.environ.setdefault("SUSPOPT_COMPILE_CACHE", "0")  # nor the command line's own
        return
    folder, kind = chosen
    os.environ.update({"JAX_COMPILATION_CACHE_DIR": folder,
                       _CACHE_OWNER: f"{kind}:{os.getpid()}",
                       "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS": "0.05",
                       "JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES": "-1"})
    if "jax" in sys.modules:  # imported before this hook (by a plugin): set it here too
        import jax

        jax.config.update("jax_compilation_cache_dir", folder)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.05)
        jax.config.update("jax_persistent_cache_min_entry_size_bytes", -1)


def pytest_unconfigure(config):
    """A run's fresh compilation cache goes with the process that made it (xdist's
    controller); the kept one stays."""
    if os.environ.get(_CACHE_OWNER) == f"fresh:{os.getpid()}":
        shutil.rmtree(os.environ["JAX_COMPILATION_CACHE_DIR"], ignore_errors=True)


def cold_env() -> dict:
    """This process's environment without the suite's compilation cache: a subprocess started
    with it compiles every kernel, as a user's first run does.  The signal tests use it, so
    that the work they interrupt lasts as long as it does for a user (with warm kernels a
    run could end before its signal arrived)."""
    if os.environ.get(_CACHE_OWNER) is None:  # the user's own cache (or none): keep it
        return {**os.environ, "SUSPOPT_COMPILE_CACHE": "0"}
    env = {k: v for k, v in os.environ.items() if k not in _CACHE_VARS}
    env["SUSPOPT_COMPILE_CACHE"] = "0"          # nor the command line's own cache
    return env


@pytest.fixture(scope="session")
def car():
    import suspopt as so

    return so.reference_car()


@pytest.fixture(scope="session")
def front(car):
    return car.corner("front")


@pytest.fixture(scope="session")
def report_grid():
    import suspopt as so

    return so.FrequencyGrid.uniform(0.1, 50.0, 0.01)


@pytest.fixture(scope="session")
def task2_road():
    import suspopt as so

    return so.PowerLawRoad(severity=10e-6, waviness=2.5)


@pytest.fixture(scope="session")
def route():
    import suspopt as so

    return so.reference_route()


def kmh(v):
    return np.asarray(v) / 3.6


def run_cli(*args):
    """``suspopt ARGS`` in this process, as a subprocess.CompletedProcess.

    The same ``suspopt.cli.main`` a user's process runs, with file descriptors 1 and 2
    captured (so C-level writes, warnings and progress bars count too), but without a
    cold interpreter and fresh compiles per call.  The entry point itself, signals and a
    cold process are tested through real subprocesses (test_cli_conventions,
    test_cli_hostile, test_report's fixture).
    """
    import io
    import subprocess
    import sys
    import tempfile

    from suspopt.cli import app as cli

    sys.stdout.flush()
    sys.stderr.flush()
    with tempfile.TemporaryFile() as fo, tempfile.TemporaryFile() as fe:
        saved_fds, saved_streams = (os.dup(1), os.dup(2)), (sys.stdout, sys.stderr)
        try:
            os.dup2(fo.fileno(), 1)
            os.dup2(fe.fileno(), 2)
            sys.stdout, sys.stderr = (io.TextIOWrapper(io.FileIO(fd, "w", closefd=False),
                                                       encoding="utf-8", line_buffering=True)
                                      for fd in (1, 2))
            try:
                code = cli.main([str(a) for a in args])
            except SystemExit as exc:  # argparse's --help / --version
                code = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            sys.stdout, sys.stderr = saved_streams
            for fd, saved in zip((1, 2), saved_fds, strict=True):
                os.dup2(saved, fd)
                os.close(saved)
        fo.seek(0)
        fe.seek(0)
        return subprocess.CompletedProcess(list(args), code, fo.read().decode("utf-8"),
                                           fe.read().decode("utf-8"))


#: The seated half car of issue 16 §2 (pitch inertia 2900 kg m^2, seat 80 kg / 50 kN/m /
#: 1000 Ns/m at 0.3 m, height 0.6 m), as a vehicle TOML; shared by the plan and cases tests.
ISSUE_16_HALF_CAR_TOML = """[vehicle]
total_sprung_mass = 1675.0
total_unsprung_mass = 185.0
wheelbase = 2.675
cog_to_front_axle = 1.07
tyre_stiffness = 230000.0
tyre_damping = 0.0
pitch_inertia = 2900.0
[vehicle.front]
spring_stiffness = 30800.0
damping = 4500.0
[vehicle.rear]
spring_stiffness = 29900.0
damping = 3500.0
[vehicle.seat]
mass = 80.0
stiffness = 50000.0
damping = 1000.0
position = 0.3
height = 0.6
"""
