"""Benchmark: the large grid (200 x 200 x 20 speeds x 3 roads) on whatever device JAX sees.

The same 2.4 M-row, four-metric grid as ``grid.py``, built by ``so.sweep``
(default grid) in a fresh subprocess on JAX's default device — a GPU when a
GPU build of JAX finds one, else the CPU.  Prints the device; reports the
cold (first call, compilation included) and warm (best later call) wall time
and the process's peak host RSS, and checks 25 rows spread over the frame
against a float64 numpy evaluation on the same quadrature nodes (<= 1e-12).

No brute-force run here (that is ``grid.py``): the point is the device figure,
and the whole script fits a few minutes.
Run ``python benchmarks/gpu.py`` (``--quick`` for a seconds-long check).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import baselines as B  # noqa: E402
from _results import write_section  # noqa: E402

NAME = "gpu"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes, a few seconds (a check)")
    ap.add_argument("--no-write", action="store_true", help="do not write RESULTS.md")
    args = ap.parse_args(argv)

    import jax

    devices = jax.devices()
    backend = jax.default_backend()
    desc = ", ".join(f"{d.platform}:{d.device_kind}" for d in devices)
    print(f"JAX {jax.__version__}, default backend {backend}, devices: {desc}", flush=True)
    method = "sweep" if B.have_sweep() else "rms"
    stiffness, damping, speeds = B.grid_axes(args.quick)
    rows = stiffness.size * damping.size * speeds.size * len(B.REFERENCE_ROADS)
    out, peak = B.run_python(B.suspopt_grid_code(args.quick, method, repeats=3))
    child = json.loads(out.strip().splitlines()[-1])
    import suspopt as so

    err = B.check_rows(child.pop("sample"), so.FrequencyGrid.default())
    print(f"  so.{method}: {child}, peak RSS {peak / 2**20:.0f} MiB; rows vs numpy {err:.1e}",
          flush=True)

    lines = []
    if args.quick:
        lines.append("**QUICK CHECK (`--quick`): reduced sizes, not a benchmark.**\n")
    lines += [
        f"Device: **{backend}** ({desc}); JAX {jax.__version__}.",
        "",
        f"The grid of `grid.py`: {stiffness.size} x {damping.size} designs x {speeds.size} "
        f"speeds x {len(B.REFERENCE_ROADS)} roads = {rows:,} rows, four metrics, by "
        f"`so.{method}` on its default grid into a DataFrame, in a fresh subprocess.",
        "",
        "| | value |",
        "| --- | ---: |",
        f"| cold (first call, compilation included) | {B.fmt_s(child['cold'])} |",
        f"| warm (best of 3 later calls) | {B.fmt_s(child['warm'])} |",
        f"| rows | {child['rows']:,} |",
        f"| rows per second, warm | {child['rows'] / child['warm']:,.0f} |",
        f"| peak host RSS | {peak / 2**20:.0f} MiB |",
        f"| 25 rows vs float64 numpy on the same nodes | {err:.1e} "
        f"{B.verdict(err <= 1e-12)} |",
    ]
    body = "\n".join(lines)
    print(body)
    if not args.no_write:
        write_section(NAME, f"Large grid on the JAX default device ({backend})", body)
    return 0 if child["rows"] == rows and err <= 1e-12 else 1


if __name__ == "__main__":
    sys.exit(main())
