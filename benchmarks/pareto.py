"""Benchmark: the gradient-traced Pareto front against pymoo's NSGA-II on the same problem.

Problem (both methods, same model and quadrature): the reference front corner on
the report's Task 2 road (Phi = 10e-6, w = 2.5) at 80 km/h; design box spring
stiffness 15 400-61 600 N/m x damping 1000-9000 Ns/m (the report's Task 2
ranges); minimise rms sprung acceleration [m/s^2] and rms dynamic tyre force [N]
(``so.FrequencyGrid.default()``).

* ``so.pareto_front`` (gradient-based Pascoletti-Serafini scalarisation, SLSQP on
  JAX gradients, arc-length re-spacing): points, model evaluations (values, and
  of those how many also gave a Jacobian), wall time (cold = with compilation,
  warm = compiled).
* pymoo NSGA-II (population evaluated as one batch through ``so.rms``): its
  non-dominated set after each generation, so the hypervolume is reported
  against the number of model evaluations used.

Hypervolume: both fronts normalised with the same ideal and nadir points (the
exact single-objective optima found by the gradient method: its ends), the same
reference point (1.1, 1.1), exact 2-D hypervolume (pymoo's ``HV`` indicator,
cross-checked with ``suspopt.optimise.dominance.hypervolume_2d``).  A dense 201-point
gradient front gives the hypervolume of the continuous front (the upper limit
for any finite set).  Distances of NSGA-II's points to the gradient front (in
normalised objectives) show how far above the exact front they lie.

pymoo is a benchmark peer only (never imported from ``src/``).
Run ``python benchmarks/pareto.py`` (well under two minutes; ``--quick`` for a
seconds-long check).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from _results import write_section  # noqa: E402

NAME = "pareto"
REF_POINT = (1.1, 1.1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes, a few seconds (a check)")
    ap.add_argument("--no-write", action="store_true", help="do not write RESULTS.md")
    ap.add_argument("--pop", type=int, default=None, help="NSGA-II population (default 100)")
    ap.add_argument("--gens", type=int, default=None, help="NSGA-II generations (default 500)")
    ap.add_argument("--seeds", type=int, default=None, help="NSGA-II seeds (default 5)")
    args = ap.parse_args(argv)

    import suspopt as so
    from suspopt.optimise.dominance import hypervolume_2d, nondominated_mask, polyline_distance

    try:
        from pymoo.algorithms.moo.nsga2 import NSGA2
        from pymoo.core.callback import Callback
        from pymoo.core.problem import Problem
        from pymoo.indicators.hv import HV
        from pymoo.optimize import minimize
    except ImportError:  # pragma: no cover
        print("pareto: pymoo is not installed (pip install pymoo); skipped")
        return 2

    qc = so.reference_car().corner("front")
    road = so.PowerLawRoad(severity=10e-6, waviness=2.5)
    speed = 80 / 3.6
    bounds = {"spring_stiffness": (15400.0, 61600.0), "damping": (1000.0, 9000.0)}
    grid = so.FrequencyGrid.default()
    n_points = 11 if args.quick else 41
    pop, gens = (24, 15) if args.quick else (100, 500)
    pop, gens = args.pop or pop, args.gens or gens
    seeds = tuple(range(1, 1 + (args.seeds or (1 if args.quick else 5))))

    # ---- gradient front (cold: includes compilation; warm: compiled)
    t0 = time.perf_counter()
    so.pareto_front(qc, road, speed, bounds, n_points=n_points, grid=grid)
    t_cold = time.perf_counter() - t0
    t0 = time.perf_counter()
    front = so.pareto_front(qc, road, speed, bounds, n_points=n_points, grid=grid)
    t_warm = time.perf_counter() - t0
    ideal, nadir = front.utopia, front.nadir
    span = nadir - ideal

    def norm(f):
        return (np.asarray(f) - ideal) / span

    hv = HV(ref_point=np.array(REF_POINT))
    g_norm = front.normalised()
    hv_grad = float(hv(g_norm))
    hv_grad_own = hypervolume_2d(g_norm, REF_POINT)
    print(f"gradient front: {len(front)} points, {front.nfev} evaluations ({front.njev} with "
          f"Jacobian), {t_warm:.2f} s warm ({t_cold:.2f} s cold), HV {hv_grad:.6f}", flush=True)

    hv_dense = same = None
    if not args.quick:
        dense = so.pareto_front(qc, road, speed, bounds, n_points=201, grid=grid)
        hv_dense = float(hv(norm(dense.points[front.objective_columns].to_numpy())))
        print(f"dense 201-point gradient front: HV {hv_dense:.6f}", flush=True)
        # as many points as NSGA-II's population (equal cardinality)
        t0 = time.perf_counter()
        same = so.pareto_front(qc, road, speed, bounds, n_points=pop, grid=grid)
        t_same = time.perf_counter() - t0
        hv_same = float(hv(norm(same.points[front.objective_columns].to_numpy())))

    # ---- NSGA-II on the same problem, population evaluated as one batch
    lo = np.array([b[0] for b in bounds.values()])
    hi = np.array([b[1] for b in bounds.values()])
    omega_count = {"n": 0}

    class SuspensionProblem(Problem):
        def __init__(self):
            super().__init__(n_var=2, n_obj=2, xl=lo, xu=hi)

        def _evaluate(self, x, out, *a, **k):
            omega_count["n"] += len(x)
            r = so.rms(qc.replace(spring_stiffness=x[:, 0], damping=x[:, 1]), road, speed,
                       ("sprung_accel", "tyre_force"), grid=grid)
            out["F"] = np.column_stack([r["sprung_accel"], r["tyre_force"]])

    class Record(Callback):
        def __init__(self):
            super().__init__()
            self.rows = []

        def notify(self, algorithm):
            f = algorithm.opt.get("F")
            self.rows.append((algorithm.evaluator.n_eval, float(hv(norm(f))), norm(f)))

    runs = []
    for seed in seeds:
        omega_count["n"] = 0
        rec = Record()
        t0 = time.perf_counter()
        res = minimize(SuspensionProblem(), NSGA2(pop_size=pop), ("n_gen", gens), seed=seed,
                       callback=rec, verbose=False)
        t_nsga = time.perf_counter() - t0
        f_final = norm(res.F)
        f_final = f_final[nondominated_mask(f_final)]
        dist = np.array([polyline_distance(g_norm, p) for p in f_final])
        # evaluations needed to reach a fraction of the gradient front's hypervolume
        reach = {}
        for frac in (0.99, 0.999, 1.0):
            hit = next((n for n, h, _ in rec.rows if h >= frac * hv_grad), None)
            reach[frac] = hit
        # at the gradient front's budget of model evaluations
        n_b, hv_b, f_b = next(((n, h, f) for n, h, f in rec.rows if n >= front.nfev),
                              rec.rows[-1])
        f_b = f_b[nondominated_mask(f_b)]
        d_b = np.array([polyline_distance(g_norm, p) for p in f_b])
        runs.append(dict(seed=seed, n_eval=omega_count["n"], time=t_nsga, hv=rec.rows[-1][1],
                         budget=(n_b, hv_b, float(np.median(d_b)), float(d_b.max())),
                         hv_own=hypervolume_2d(f_final, REF_POINT), points=len(f_final),
                         dist_med=float(np.median(dist)), dist_max=float(dist.max()),
                         reach=reach, history=[(n, h) for n, h, _ in rec.rows]))
        print(f"NSGA-II seed {seed}: {omega_count['n']} evaluations, {t_nsga:.1f} s, HV "
              f"{rec.rows[-1][1]:.6f}, {len(f_final)} points, distance to gradient front "
              f"median {np.median(dist):.2e} max {dist.max():.2e}", flush=True)

    # ---- table
    lines = []
    if args.quick:
        lines.append("**QUICK CHECK (`--quick`): reduced sizes, not a benchmark.**\n")
    lines += [
        "Problem: reference front corner, Task 2 road (Phi 10e-6, w 2.5), 80 km/h; box "
        "spring stiffness 15 400-61 600 N/m x damping 1000-9000 Ns/m; minimise rms sprung "
        "acceleration and rms tyre force (default quadrature, "
        f"{grid.size} nodes). Hypervolume in objectives normalised by the exact ideal/nadir "
        f"(the gradient front's ends), reference point {REF_POINT}; pymoo `HV` (own exact "
        "2-D routine agrees to the digits shown). One run, one machine.",
        "",
        "| method | points | model evaluations | wall time [s] | hypervolume | HV / continuous "
        "front | distance to gradient front (median / max) |",
        "| --- | ---: | ---: | ---: | ---: | ---: | --- |",
        f"| `so.pareto_front` (gradient, SLSQP + JAX) | {len(front)} | {front.nfev} "
        f"({front.njev} with Jacobian) | {t_warm:.2f} warm, {t_cold:.2f} cold | "
        f"{hv_grad:.6f} | {_ratio(hv_grad, hv_dense)} | 0 (reference) |",
    ]
    if same is not None:
        lines.append(f"| `so.pareto_front`, {pop} points (NSGA-II's population size) | {pop} | "
                     f"{same.nfev} ({same.njev} with Jacobian) | {t_same:.2f} warm | "
                     f"{hv_same:.6f} | {_ratio(hv_same, hv_dense)} | 0 (reference) |")
    if hv_dense is not None:
        lines.append(f"| `so.pareto_front`, 201 points (≈ continuous front) | 201 | "
                     f"{dense.nfev} | — | {hv_dense:.6f} | 1 | — |")
    for r in runs:
        lines.append(f"| pymoo NSGA-II pop {pop} x {gens} gen, seed {r['seed']} | {r['points']} "
                     f"| {r['n_eval']} | {r['time']:.2f} | {r['hv']:.6f} | "
                     f"{_ratio(r['hv'], hv_dense)} | {r['dist_med']:.1e} / {r['dist_max']:.1e} |")
    lines += ["", "NSGA-II's hypervolume against evaluations used (seed "
              f"{runs[0]['seed']}; the gradient front's is {hv_grad:.6f} with {front.nfev}):",
              "", "| evaluations | " + " | ".join(str(n) for n, _ in _pick(runs[0]['history']))
              + " |", "| --- |" + " ---: |" * len(_pick(runs[0]['history'])),
              "| hypervolume | " + " | ".join(f"{h:.5f}" for _, h in _pick(runs[0]['history']))
              + " |", ""]
    for frac in (0.99, 0.999, 1.0):
        got = [r["reach"][frac] for r in runs]
        lines.append(f"- evaluations NSGA-II needed to reach {frac:g} x the gradient front's "
                     "hypervolume: " + ", ".join("not reached" if g is None else str(g)
                                                 for g in got)
                     + f" (seeds {', '.join(str(r['seed']) for r in runs)})")
    lines.append(f"- NSGA-II at the gradient front's budget ({front.nfev} evaluations): "
                 + "; ".join(f"seed {r['seed']}: HV {r['budget'][1]:.6f} after {r['budget'][0]}"
                             f", distance median {r['budget'][2]:.1e} / max {r['budget'][3]:.1e}"
                             for r in runs))
    lines.append("- every gradient evaluation is one forward-mode Jacobian (2 tangents) with the "
                 "values; NSGA-II's are values only, one population per batched call")
    lines.append(f"- own 2-D hypervolume vs pymoo `HV`: gradient {hv_grad_own:.6f} vs "
                 f"{hv_grad:.6f}; NSGA-II seed {runs[0]['seed']} {runs[0]['hv_own']:.6f} vs "
                 f"{runs[0]['hv']:.6f}")
    body = "\n".join(lines)
    print(body)
    if not args.no_write:
        write_section(NAME, "Pareto front: gradient scalarisation vs NSGA-II", body)
    return 0


def _ratio(a, b):
    return "—" if b is None else f"{a / b:.5f}"


def _pick(history, k=8):
    idx = np.unique(np.round(np.geomspace(1, len(history), k)).astype(int) - 1)
    return [history[i] for i in idx]


if __name__ == "__main__":
    sys.exit(main())
