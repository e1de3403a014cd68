"""Benchmark: a 200 x 200 x 20 speeds x 3 roads grid (2.4 M rows, four metrics).

Stiffness 15-62 kN/m x damping 1-9 kNs/m (200 each) x 20 speeds 5-30 m/s x the
three reference roads, four metrics (sprung-mass acceleration rms, its
Wk-weighted rms, tyre-force rms, travel rms) into a tidy pandas DataFrame:

* suspopt: ``so.sweep(...)`` with its default frequency grid, in a fresh
  subprocess that does only this (its peak RSS is the memory figure); cold =
  first call (compilation included), warm = best later call;
* brute force: the hand-written numba loop on the report's 4991-point rule,
  evaluating every (design, road, speed) — no speed scaling, |H|^2 recomputed
  for each — plus building the same DataFrame.  The faster of the serial and
  ``parallel=True`` builds (timed on a subset) runs the whole grid, unless that
  would take more than ``--max-brute`` seconds; then a representative subset
  of the designs is timed and scaled linearly (said in the results).

Before timing, the numba loop is checked against ``so.sweep`` on the report's
rule (1e-9 relative) and suspopt's default-grid values against the brute
force (the difference is the report rule's own quadrature error).

Targets: suspopt warm <= 2 % of the brute-force time; peak RSS <= 2.5 GB.
Run ``python benchmarks/grid.py`` (``--quick`` for a seconds-long check).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import baselines as B  # noqa: E402
from _results import write_section  # noqa: E402

NAME = "grid"
TOL = 1e-9
TIME_TARGET = 0.02
MEMORY_TARGET = 2.5e9


def _suspopt_values(so, method, qc, roads, stiffness, damping, speeds, grid):
    """(n_s, n_d, n_roads, n_speeds, 4) metrics from suspopt, in GRID_METRICS order."""
    if method == "sweep":
        df = so.sweep(qc, road=roads, speed=speeds, output=("sprung_accel", "tyre_force",
                                                            "travel"),
                      weighting="Wk", grid=grid, progress=False, spring_stiffness=stiffness,
                      damping=damping)
        return np.stack([B.frame_values(df, m, spring_stiffness=stiffness, damping=damping,
                                        road=np.array(list(roads)), speed=speeds)
                         for m in B.GRID_METRICS], -1)
    batch = qc.replace(spring_stiffness=stiffness[:, None, None, None],
                       damping=damping[None, :, None, None])
    sev = np.array([float(r.severity) for r in roads.values()])[None, None, :, None]
    wav = np.array([float(r.waviness) for r in roads.values()])[None, None, :, None]
    road = so.PowerLawRoad(severity=sev, waviness=wav)
    v = speeds[None, None, None, :]
    r = so.rms(batch, road, v, ("sprung_accel", "tyre_force", "travel"), grid=grid)
    rw = so.rms(batch, road, v, "sprung_accel", grid=grid, weighting="Wk")
    return np.stack([r["sprung_accel"], rw, r["tyre_force"], r["travel"]], -1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes, a few seconds (a check)")
    ap.add_argument("--max-brute", type=float, default=240.0,
                    help="longest brute-force run [s] before a subset is timed and scaled")
    ap.add_argument("--no-write", action="store_true", help="do not write RESULTS.md")
    args = ap.parse_args(argv)

    import pandas  # noqa: F401 - imported before anything is timed

    import suspopt as so

    corner = B.front_corner()
    stiffness, damping, speeds = B.grid_axes(args.quick)
    road_names = list(B.REFERENCE_ROADS)
    roads = {k: so.PowerLawRoad(severity=s, waviness=w) for k, (s, w) in B.REFERENCE_ROADS.items()}
    n_designs = stiffness.size * damping.size
    rows = n_designs * len(roads) * speeds.size
    method = "sweep" if B.have_sweep() else "rms"
    print(f"grid: {stiffness.size} x {damping.size} designs x {speeds.size} speeds x "
          f"{len(roads)} roads = {rows:,} rows; suspopt via so.{method}", flush=True)
    qc = so.reference_car().corner("front")

    # ---- checks: numba brute force vs suspopt on a few designs
    ci = np.unique(np.linspace(0, stiffness.size - 1, 4).round().astype(int))
    cj = np.unique(np.linspace(0, damping.size - 1, 4).round().astype(int))
    cs, cd = stiffness[ci], damping[cj]
    C, D = (x.ravel() for x in np.meshgrid(cs, cd, indexing="ij"))
    brute = B.numba_grid(corner, C, D, speeds, B.REFERENCE_ROADS, parallel=False)
    brute = brute.reshape(cs.size, cd.size, len(roads), speeds.size, 4)
    exact = _suspopt_values(so, method, qc, roads, cs, cd, speeds, so.FrequencyGrid.uniform())
    default = _suspopt_values(so, method, qc, roads, cs, cd, speeds, None)
    err_exact = B.max_rel(brute, exact)
    err_default = [B.max_rel(default[..., m], brute[..., m]) for m in range(4)]
    print(f"  numba vs suspopt on the report's rule: {err_exact:.2e}; default grid vs report's "
          f"rule: {max(err_default):.2e}", flush=True)

    # ---- brute force timing
    Cf, Df = (x.ravel() for x in np.meshgrid(stiffness, damping, indexing="ij"))
    probe = np.unique(np.linspace(0, n_designs - 1, max(4, n_designs // 100)).round()
                      .astype(int))
    per = {}
    for par in (False, True):
        B.numba_grid(corner, Cf[:2], Df[:2], speeds, B.REFERENCE_ROADS, parallel=par)  # compile
        t0 = time.perf_counter()
        B.numba_grid(corner, Cf[probe], Df[probe], speeds, B.REFERENCE_ROADS, parallel=par)
        per[par] = (time.perf_counter() - t0) / probe.size
    par = per[True] < per[False]
    est = per[par] * n_designs
    label = f"parallel ({B.numba_threads()} threads)" if par else "serial"
    print(f"  brute force per design: serial {B.fmt_s(per[False])}, parallel "
          f"{B.fmt_s(per[True])}; estimate for all {B.fmt_s(est)}", flush=True)
    if est <= args.max_brute:
        sel = np.arange(n_designs)
    else:
        count = max(4, int(n_designs * 0.5 * args.max_brute / est))
        sel = np.unique(np.linspace(0, n_designs - 1, count).round().astype(int))
    t0 = time.perf_counter()
    vals = B.numba_grid(corner, Cf[sel], Df[sel], speeds, B.REFERENCE_ROADS, parallel=par)
    t_loop = time.perf_counter() - t0
    t0 = time.perf_counter()
    if sel.size == n_designs:
        frame = B.grid_frame(vals, stiffness, damping, speeds, road_names)
    else:  # frame of the subset: its rows stand for the same share of the whole frame
        frame = B.grid_frame(vals, stiffness[:1], Df[sel], speeds, road_names)
    t_frame = time.perf_counter() - t0
    assert len(frame) == sel.size * len(roads) * speeds.size
    del frame, vals
    scale = n_designs / sel.size
    t_brute = (t_loop + t_frame) * scale
    print(f"  brute force: loop {B.fmt_s(t_loop)} + DataFrame {B.fmt_s(t_frame)} on "
          f"{sel.size} designs -> {B.fmt_s(t_brute)} for all", flush=True)

    # ---- suspopt in a subprocess (time and peak memory of this work alone)
    out, peak = B.run_python(B.suspopt_grid_code(args.quick, method, repeats=2))
    child = json.loads(out.strip().splitlines()[-1])
    err_rows = B.check_rows(child.pop("sample"), so.FrequencyGrid.default())
    print(f"  suspopt: {child} peak RSS {peak / 2**20:.0f} MiB; its rows vs numpy on the same "
          f"nodes {err_rows:.1e}", flush=True)
    t_so = child["warm"]
    ratio = t_so / t_brute

    lines = []
    if args.quick:
        lines.append("**QUICK CHECK (`--quick`): reduced sizes, not a benchmark.**\n")
    nodes = so.FrequencyGrid.default().size
    lines += [
        f"{stiffness.size} stiffness ({stiffness[0] / 1e3:g}-{stiffness[-1] / 1e3:g} kN/m) x "
        f"{damping.size} damping ({damping[0] / 1e3:g}-{damping[-1] / 1e3:g} kNs/m) x "
        f"{speeds.size} speeds ({speeds[0]:g}-{speeds[-1]:g} m/s) x {len(roads)} roads "
        f"({', '.join(road_names)}) = {rows:,} rows, four metrics "
        f"({', '.join(B.GRID_METRICS)}), front corner of the reference car, into a pandas "
        "DataFrame.",
        "",
        f"* suspopt: `so.{method}` "
        + ("" if method == "sweep" else "(stand-in until `so.sweep` exists: `so.rms` on a "
           "broadcast batch, every speed evaluated) ")
        + f"on its default grid ({nodes} nodes), in a fresh subprocess; warm = best of 2 "
          "calls after the first (its refined-rule cache emptied before each).",
        f"* brute force: numba loop ({label}, fastmath, chosen as the faster on "
        f"{probe.size} designs: serial {B.fmt_s(per[False])}, parallel {B.fmt_s(per[True])} "
        f"per design) on the report's 4991-point rule for every (design, road, speed), "
        "plus the DataFrame; "
        + ("the whole grid was run." if sel.size == n_designs else
           f"timed on {sel.size} of the {n_designs} designs and scaled linearly "
           f"(x {scale:.3g}); the full run would take more than {args.max_brute:g} s."),
        f"* checks: numba loop vs suspopt on the report's rule, max relative difference "
        f"{err_exact:.1e} (required <= {TOL:g}); suspopt default grid vs the report's rule "
        f"per metric: " + ", ".join(f"{m} {e:.1e}" for m, e in zip(B.GRID_METRICS, err_default,
                                                                 strict=True))
        + " (the report rule's quadrature error); 25 rows of the subprocess's frame vs a "
          f"float64 numpy evaluation on the same nodes {err_rows:.1e}.",
        "",
        "| | time | notes |",
        "| --- | ---: | --- |",
        f"| brute force, loop | {B.fmt_s(t_loop * scale)} | "
        f"{'scaled' if scale != 1 else 'measured'} |",
        f"| brute force, DataFrame | {B.fmt_s(t_frame * scale)} | |",
        f"| brute force, total | {B.fmt_s(t_brute)} | |",
        f"| suspopt, cold (first call, compiles) | {B.fmt_s(child['cold'])} | |",
        f"| suspopt, warm | {B.fmt_s(t_so)} | {child['rows']:,} rows, columns "
        f"{', '.join(child['columns'])}; DataFrame {child['nbytes'] / 2**20:.0f} MiB |",
        f"| suspopt process peak RSS | {peak / 2**20:.0f} MiB | VmHWM of the child |",
        "",
        "| target | measured | verdict |",
        "| --- | ---: | --- |",
        f"| suspopt warm <= 2 % of brute force | {100 * ratio:.3g} % ({1 / ratio:.0f}x faster) | "
        f"{B.verdict(ratio <= TIME_TARGET)} |",
        f"| peak memory <= 2.5 GB | {peak / 1e9:.2f} GB | {B.verdict(peak <= MEMORY_TARGET)} |",
        f"| rows = {rows:,} | {child['rows']:,} | {B.verdict(child['rows'] == rows)} |",
        f"| brute force = suspopt on the report's rule (<= {TOL:g}) | {err_exact:.1e} | "
        f"{B.verdict(err_exact <= TOL)} |",
        f"| frame rows = numpy on the same nodes (<= {TOL:g}) | {err_rows:.1e} | "
        f"{B.verdict(err_rows <= TOL)} |",
    ]
    body = "\n".join(lines)
    print(body)
    if not args.no_write:
        write_section(NAME, "Large grid: 2.4 M rows, suspopt vs brute force", body)
    return 0 if max(err_exact, err_rows) <= TOL and child["rows"] == rows else 1


if __name__ == "__main__":
    sys.exit(main())
