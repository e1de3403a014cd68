"""Benchmark: the report's Task 2.2 sweep, six ways, side by side in one run.

Front corner of the reference car, spring stiffness [0.5, 0.75, 1, 1.25, 1.5, 2]
x 30 800 N/m x damping 1000:100:9000 Ns/m (486 designs), Task 2 road
(severity 10e-6, waviness 2.5) at 80 km/h, the report's 4991-point rule
(``so.FrequencyGrid.uniform()``), rms of sprung-mass acceleration and dynamic
tyre force:

(a) the report's MATLAB loop ported literally to numpy (two 4x4 inverses per
    frequency per design);
(b) python-control ``frequency_response`` per design;
(c) ``scipy.signal.freqresp`` per design and output;
(d) a vectorised numpy closed form;
(e) a hand-written numba loop over the closed form, serial and ``parallel=True``
    (warm: timed after compilation);
(f) suspopt: ``so.rms`` on a broadcast QuarterCar batch and ``so.sweep`` (when
    present), warm (after the first call) and cold (first call in a fresh
    process, compilation included, measured in a subprocess).

All methods must agree to 1e-9 relative before anything is timed.
Targets: suspopt warm <= 1.5x the compiled loop's time (the faster of serial
and parallel), and >= 3000x faster than the report's loop.

Run ``python benchmarks/task22.py`` (``--quick`` for a seconds-long check).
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

NAME = "task22"
TOL = 1e-9  # agreement required between methods [relative]


def _suspopt_code(kind, ks, ds):
    """Source of a child process that times suspopt's first and second call."""
    call = {
        "rms": "so.rms(qc.replace(spring_stiffness=ks[:, None], damping=ds[None, :]), road, "
               "speed, ('sprung_accel', 'tyre_force'), grid=grid)",
        "sweep": "so.sweep(qc, road=road, speed=speed, output=('sprung_accel', 'tyre_force'), "
                 "grid=grid, progress=False, spring_stiffness=ks, damping=ds)",
    }[kind]
    return f"""
import time, json
t0 = time.perf_counter()
import suspopt as so
t1 = time.perf_counter()
import numpy as np
ks = np.array({ks.tolist()!r}); ds = np.array({ds.tolist()!r})
qc = so.reference_car().corner("front")
road = so.PowerLawRoad(severity={B.TASK2_SEVERITY!r}, waviness={B.TASK2_WAVINESS!r})
speed = {B.TASK2_SPEED!r}
grid = so.FrequencyGrid.uniform()
t2 = time.perf_counter()
r = {call}
t3 = time.perf_counter()
r = {call}
t4 = time.perf_counter()
print(json.dumps(dict(import_s=t1 - t0, setup_s=t2 - t1, first_s=t3 - t2, second_s=t4 - t3)))
"""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes, a few seconds (a check)")
    ap.add_argument("--full-baselines", action="store_true",
                    help="run the slow Python-loop baselines on all 486 designs, not a subset")
    ap.add_argument("--no-write", action="store_true", help="do not write RESULTS.md")
    args = ap.parse_args(argv)

    import suspopt as so

    corner = B.front_corner()
    if args.quick:
        ks = np.array([0.5, 1.0, 2.0]) * corner["spring_stiffness"]
        ds = np.arange(1000.0, 9001.0, 2000.0)
        n_slow, min_total = 2, 0.05
    else:
        ks = B.TASK22_STIFFNESS_FACTORS * corner["spring_stiffness"]
        ds = B.TASK22_DAMPING
        n_slow, min_total = (None if args.full_baselines else 54), 1.0
    n = ks.size * ds.size
    sev, wav, speed = B.TASK2_SEVERITY, B.TASK2_WAVINESS, B.TASK2_SPEED
    prob = (corner, ks, ds, sev, wav, speed)
    subset = None if n_slow is None else B.subset_designs(ks.size, ds.size, n_slow)
    n_sub = n if subset is None else len(subset)
    print(f"Task 2.2: {ks.size} stiffness x {ds.size} damping = {n} designs; slow baselines on "
          f"{n_sub} designs", flush=True)

    # ---- suspopt (also the reference values every method is checked against)
    qc = so.reference_car().corner("front")
    road = so.PowerLawRoad(severity=sev, waviness=wav)
    grid = so.FrequencyGrid.uniform()
    batch = qc.replace(spring_stiffness=ks[:, None], damping=ds[None, :])
    outs = ("sprung_accel", "tyre_force")

    def so_rms():
        return so.rms(batch, road, speed, outs, grid=grid)

    ref = so_rms()
    ref_a, ref_f = ref["sprung_accel"], ref["tyre_force"]
    sweep_ok = B.have_sweep()

    def so_sweep():
        return so.sweep(qc, road=road, speed=speed, output=outs, grid=grid, progress=False,
                        spring_stiffness=ks, damping=ds)

    def so_rms_default():
        return so.rms(batch, road, speed, outs)

    results = {}  # name -> (rms_a, rms_f) of the timed runs (checked again below)
    timings = {}  # name -> dict(per_design, full, measured_designs, note)

    def record(name, t_measured, n_measured, note=""):
        timings[name] = dict(per_design=t_measured / n_measured, full=t_measured / n_measured * n,
                             n_measured=n_measured, note=note)
        print(f"  {name:<34s} {B.fmt_s(timings[name]['full']):>10s}  ({n_measured} designs"
              f"{', scaled' if n_measured != n else ''}) {note}", flush=True)

    # ---- check before timing: every method against suspopt (the Python loops on two
    # designs, the others on all); these calls also warm up imports and compilers
    pre = {}
    two = [(0, 0), (ks.size - 1, ds.size - 1)]
    for name, fn in (("report", B.report_loop), ("control", B.control_loop),
                     ("scipy", B.scipy_loop)):
        a, f = fn(*prob, designs=two)
        m = ~np.isnan(a)
        pre[name] = max(B.max_rel(a[m], ref_a[m]), B.max_rel(f[m], ref_f[m]))
    first_call = {}
    for name, fn in (("numpy", lambda: B.numpy_task22(*prob)),
                     ("numba", lambda: B.numba_task22(*prob)),
                     ("numba parallel", lambda: B.numba_task22(*prob, parallel=True))):
        t0 = time.perf_counter()
        a, f = fn()
        first_call[name] = time.perf_counter() - t0
        pre[name] = max(B.max_rel(a, ref_a), B.max_rel(f, ref_f))
    if sweep_ok:
        r = so_sweep()
        pre["sweep"] = max(
            B.max_rel(B.frame_values(r, "sprung_accel_rms", spring_stiffness=ks, damping=ds),
                      ref_a),
            B.max_rel(B.frame_values(r, "tyre_force_rms", spring_stiffness=ks, damping=ds),
                      ref_f))
    print("  check before timing (max rel. diff. to so.rms): "
          + ", ".join(f"{k} {v:.1e}" for k, v in pre.items()), flush=True)
    if max(pre.values()) > TOL:
        print(f"  methods disagree by more than {TOL:g}: nothing timed", flush=True)
        return 1

    for name, fn in (("(a) report's loop (numpy inv)", B.report_loop),
                     ("(b) python-control per design", B.control_loop)):
        t0 = time.perf_counter()
        results[name] = fn(*prob, designs=subset)
        record(name, time.perf_counter() - t0, n_sub)
    # (c) scipy: fast enough for all designs
    t0 = time.perf_counter()
    results["(c) scipy.signal.freqresp"] = B.scipy_loop(*prob)
    record("(c) scipy.signal.freqresp", time.perf_counter() - t0, n)
    # (d) numpy closed form
    results["(d) numpy closed form"] = B.numpy_task22(*prob)
    best, med, k = B.best_time(lambda: B.numpy_task22(*prob), min_total=min_total)
    record("(d) numpy closed form", best, n, f"best of {k}, median {B.fmt_s(med)}")
    # (e) numba, serial and parallel (compile first, then time)
    for par in (False, True):
        label = f"parallel ({B.numba_threads()} threads)" if par else "serial"
        name = f"(e) numba loop, {label}"
        t_compile = first_call["numba parallel" if par else "numba"]
        results[name] = B.numba_task22(*prob, parallel=par)
        best, med, k = B.best_time(lambda p=par: B.numba_task22(*prob, parallel=p),
                                   min_total=min_total)
        record(name, best, n, f"best of {k}, median {B.fmt_s(med)}; compile+first "
               f"{B.fmt_s(t_compile)}")
    # (f) suspopt warm
    so_rows = [("(f) suspopt so.rms batch", so_rms)]
    if sweep_ok:
        so_rows.append(("(f) suspopt so.sweep", so_sweep))
    for name, fn in so_rows:
        r = fn()
        if isinstance(r, dict):
            results[name] = (r["sprung_accel"], r["tyre_force"])
        else:
            results[name] = (B.frame_values(r, "sprung_accel_rms", spring_stiffness=ks, damping=ds),
                             B.frame_values(r, "tyre_force_rms", spring_stiffness=ks, damping=ds))
        best, med, k = B.best_time(fn, min_total=min_total)
        record(name + ", warm", best, n, f"best of {k}, median {B.fmt_s(med)}")
    r = so_rms_default()
    results["(info) suspopt so.rms, default grid"] = (r["sprung_accel"], r["tyre_force"])
    best, med, k = B.best_time(so_rms_default, min_total=min_total)
    record("(info) suspopt so.rms, default grid", best, n,
           f"best of {k}; {so.FrequencyGrid.default().size} nodes, not the report's rule")

    # ---- agreement (every method vs suspopt on the report's rule)
    agree = {}
    for name, (a, f) in results.items():
        m = ~np.isnan(a)
        agree[name] = max(B.max_rel(a[m], ref_a[m]), B.max_rel(f[m], ref_f[m]))
    worst = max(v for k, v in agree.items() if not k.startswith("(info)"))
    print(f"  worst disagreement between methods: {worst:.2e} (required <= {TOL:g})", flush=True)

    # ---- cold: first call in a fresh process
    cold = {}
    for kind in ["rms"] + (["sweep"] if sweep_ok else []):
        out, peak = B.run_python(_suspopt_code(kind, ks, ds))
        cold[kind] = json.loads(out.strip().splitlines()[-1]) | {"peak_rss": peak}
        print(f"  cold {kind}: {cold[kind]}", flush=True)

    # ---- targets
    numba_names = [k for k in timings if k.startswith("(e)")]
    compiled = min(timings[k]["full"] for k in numba_names)
    compiled_name = min(numba_names, key=lambda k: timings[k]["full"])
    report = timings["(a) report's loop (numpy inv)"]["full"]
    so_names = [k for k in timings if k.startswith("(f)")]
    targets = []
    for k in so_names:
        t = timings[k]["full"]
        targets.append((f"{k} <= 1.5 x compiled loop", f"{t / compiled:.2f} x",
                        t / compiled <= 1.5))
        targets.append((f"{k}: report's loop / suspopt >= 3000", f"{report / t:,.0f} x",
                        report / t >= 3000))
    targets.append((f"all methods agree to {TOL:g}", f"{worst:.1e}", worst <= TOL))

    # ---- write
    lines = []
    if args.quick:
        lines.append("**QUICK CHECK (`--quick`): reduced sizes, not a benchmark.**\n")
    lines += [
        f"Front corner, {ks.size} stiffness x {ds.size} damping = {n} designs, road severity "
        f"{sev:g}, waviness {wav:g}, {speed * 3.6:g} km/h, the report's rule "
        f"({grid.size} nodes, 0.1:0.01:50 Hz), rms of sprung-mass acceleration and tyre force. "
        f"The Python-loop baselines (a, b) ran on {n_sub} of the {n} designs spread over the "
        f"grid; their time for all designs is that time scaled linearly (each design is the "
        "same work). Warm times are the best of several calls after a first (compiling) call. "
        "The last column compares each method's rms values with suspopt's on the same rule "
        "(the default-grid row differs by the report rule's own quadrature error).",
        "",
        "| method | time for all designs | per design | designs timed | vs compiled loop | "
        "max rel. diff. to suspopt | notes |",
        "| --- | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    for k, t in timings.items():
        lines.append(f"| {k} | {B.fmt_s(t['full'])} | {B.fmt_s(t['per_design'])} | "
                     f"{t['n_measured']}{' (scaled)' if t['n_measured'] != n else ''} | "
                     f"{t['full'] / compiled:.3g} x | "
                     f"{agree.get(k.replace(', warm', ''), float('nan')):.1e} | {t['note']} |")
    lines += ["", "Cold start (fresh Python process; first call includes JAX tracing and XLA "
              "compilation):", "",
              "| path | `import suspopt` | setup (JAX import, car, grid) | first call | "
              "second call | peak RSS |", "| --- | ---: | ---: | ---: | ---: | ---: |"]
    for kind, c in cold.items():
        lines.append(f"| so.{kind} | {B.fmt_s(c['import_s'])} | {B.fmt_s(c['setup_s'])} | "
                     f"{B.fmt_s(c['first_s'])} | {B.fmt_s(c['second_s'])} | "
                     f"{c['peak_rss'] / 2**20:.0f} MiB |")
    if not sweep_ok:
        lines += ["", "`so.sweep` was not available in this checkout; suspopt is timed through "
                  "`so.rms` on a broadcast batch only."]
    lines += ["", f"Targets (compiled loop = {compiled_name}, {B.fmt_s(compiled)}):", "",
              "| target | measured | verdict |", "| --- | ---: | --- |"]
    lines += [f"| {t} | {m} | {B.verdict(ok)} |" for t, m, ok in targets]
    body = "\n".join(lines)
    print(body)
    if not args.no_write:
        write_section(NAME, "Task 2.2 sweep: the report's loop vs baselines vs suspopt", body)
    return 0 if worst <= TOL else 1


if __name__ == "__main__":
    sys.exit(main())
