"""Run every benchmark in sequence, each in its own fresh Python process.

    python benchmarks/run_all.py            # the full set (see README.md for durations)
    python benchmarks/run_all.py --quick    # tiny sizes: checks that everything runs
    python benchmarks/run_all.py task22 grid   # only these

Each script writes its own section of ``benchmarks/RESULTS.md`` (machine,
date, commit, figures, each target's ratio with PASS/FAIL).  A separate
process per script keeps one benchmark's compiled code, caches and memory
from affecting the next one's timings or peak-RSS figures.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
_FIRST = ("task22", "half_car", "grid", "stream", "accuracy", "gpu")
_NOT_BENCHMARKS = {"baselines", "run_all"}
#: Every benchmark script here (these first, then any other ``*.py`` not starting with "_",
#: e.g. speedplan.py); each takes --quick and --no-write.
SCRIPTS = _FIRST + tuple(sorted(p.stem for p in HERE.glob("*.py") if not p.stem.startswith("_")
                                and p.stem not in _NOT_BENCHMARKS and p.stem not in _FIRST))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", metavar="NAME",
                    help=f"benchmarks to run (default all: {', '.join(SCRIPTS)})")
    ap.add_argument("--quick", action="store_true", help="pass --quick to every script")
    ap.add_argument("--no-write", action="store_true", help="pass --no-write to every script")
    args = ap.parse_args(argv)
    names = args.names or list(SCRIPTS)
    unknown = sorted(set(names) - set(SCRIPTS))
    if unknown:
        ap.error(f"unknown benchmark {unknown[0]!r}; choose from {', '.join(SCRIPTS)}")
    flags = (["--quick"] if args.quick else []) + (["--no-write"] if args.no_write else [])
    env = dict(os.environ, PYTHONUNBUFFERED="1", MPLBACKEND="Agg")
    summary = []
    t_all = time.perf_counter()
    for name in names:
        print(f"\n=== {name} {' '.join(flags)}", flush=True)
        t0 = time.perf_counter()
        rc = subprocess.run([sys.executable, str(HERE / f"{name}.py"), *flags], env=env).returncode
        summary.append((name, rc, time.perf_counter() - t0))
    print("\n=== summary")
    for name, rc, t in summary:
        state = "ok" if rc == 0 else ("skipped" if rc == 2 else f"FAILED (exit {rc})")
        print(f"  {name:<10s} {t:7.1f} s  {state}")
    print(f"  total      {time.perf_counter() - t_all:7.1f} s"
          + ("" if args.no_write else f"; results in {HERE / 'RESULTS.md'}"))
    return 0 if all(rc in (0, 2) for _, rc, _ in summary) else 1


if __name__ == "__main__":
    sys.exit(main())
