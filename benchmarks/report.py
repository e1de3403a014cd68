"""Wall time of ``suspopt report`` from a cold process (issue 5: at most 45 s on 2 cores;
issue 19: at most 15 s).

Runs ``python -m suspopt.cli report --out TMP --quiet`` in fresh processes (interpreter
start, imports, JAX compilation, every computation and every file included) and
reports the best, median and worst wall time and the children's peak RSS, with the
time of a bare ``python -c "import suspopt"`` beside it for scale.  Cold runs have the
command line's compilation cache off (``SUSPOPT_COMPILE_CACHE=0``: every kernel
compiled, as a first run on a machine); the warm runs share a cache folder of their own
that a first run filled (a later run).  ``--quick`` runs once each, ``--no-write``
prints only.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from _results import write_section  # noqa: E402

NAME = "report"
TARGET_S = 45.0
TARGET_19_S = 15.0


def _run(args, cache=None):
    """Wall time [s] of ``python ARGS``; ``cache`` the compilation cache folder (None: off)."""
    env = {k: v for k, v in os.environ.items() if k != "JAX_COMPILATION_CACHE_DIR"}
    env["SUSPOPT_COMPILE_CACHE"] = "0" if cache is None else str(cache)
    t = time.perf_counter()
    r = subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed ({r.returncode}): {r.stderr.strip()}")
    return wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one run")
    ap.add_argument("--no-write", action="store_true", help="print only; leave RESULTS.md")
    args = ap.parse_args(argv)
    runs = 1 if args.quick else 3

    walls, warm = [], []
    with tempfile.TemporaryDirectory() as tmp:
        report = ["-m", "suspopt.cli", "report", "--quiet", "--out"]
        for i in range(runs):
            out = Path(tmp) / f"R{i}"
            walls.append(_run(report + [str(out)]))
            n_png = len(list(out.glob("*.png")))
            n_csv = len(list(out.glob("*.csv")))
        cache = Path(tmp) / "xla"
        _run(report + [str(Path(tmp) / "fill")], cache)        # a first run fills the cache
        for i in range(runs):
            warm.append(_run(report + [str(Path(tmp) / f"W{i}")], cache))
    peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    bare = min(_run(["-c", "import suspopt"]) for _ in range(3))
    best, med = min(walls), statistics.median(walls)
    verdict = "PASS" if max(walls) <= TARGET_S else "FAIL"
    fast = "PASS" if max(walls) <= TARGET_19_S else "FAIL"
    body = "\n".join([
        f"`suspopt report` on the embedded reference data, each run a fresh process "
        f"({runs} run{'s' if runs > 1 else ''} each way); it wrote {n_png} figures and "
        f"{n_csv} tables plus report.md, index.html and summary.json. Cold: the command "
        "line's compilation cache off (every kernel compiled, as a first run on a "
        "machine); warm: a cache folder a first run filled (a later run).", "",
        "| | cold | warm cache |", "| --- | ---: | ---: |",
        f"| wall time, best | {best:.1f} s | {min(warm):.1f} s |",
        f"| wall time, median | {med:.1f} s | {statistics.median(warm):.1f} s |",
        f"| wall time, worst | {max(walls):.1f} s | {max(warm):.1f} s |",
        f"| `python -c \"import suspopt\"` (interpreter start + lazy import) | {bare:.2f} s | |",
        f"| peak RSS of a report process | {peak_mib:.0f} MiB | |", "",
        "| target | measured | verdict |", "| --- | ---: | --- |",
        f"| cold `suspopt report` <= {TARGET_S:.0f} s (issue 5) | {max(walls):.1f} s (worst) | "
        f"**{verdict}** |",
        f"| cold `suspopt report` <= {TARGET_19_S:.0f} s (issue 19) | {max(walls):.1f} s "
        f"(worst) | **{fast}** |",
    ])
    print(body)
    if not args.no_write:
        write_section(NAME, "suspopt report from a cold process", body)
    return 0 if verdict == "PASS" else 1


if __name__ == "__main__":
    sys.exit(main())
