"""Benchmark: quadrature accuracy against node count (default rule family vs uniform rule).

Mean squares over 0.1-50 Hz of every output (sprung_accel, travel,
tyre_force, sprung_disp, unsprung_disp) and of Wk-weighted sprung_accel, for
designs spread over the family c_s 15-62 kN/m, d_s 1-9 kNs/m (front and rear
sprung mass), the three reference roads and speeds 5-30 m/s, by

* ``so.FrequencyGrid.gauss_log(panels, nodes_per_panel)`` for several panel
  and node counts, and ``so.FrequencyGrid.default()``;
* ``so.FrequencyGrid.uniform(df=...)`` (the report's Riemann rule) for several df;

against adaptive quadrature (``scipy.integrate.quad`` in ln omega, epsrel
1e-13, breakpoints at the resonances from the eigenvalues of A and at the
Wk corner frequencies; integrand written here in plain Python, independent of
suspopt), itself cross-checked against a 32 000-node Gauss-Legendre rule.

Writes a table of the worst relative error vs node count and the plot
``benchmarks/accuracy.png``.  Target (issue 3): the default rule has at most
256 nodes and a worst error <= 1e-8.

Second section (``half_car_accuracy``, issue 10): the half car's default rule
(:func:`suspopt.half_car_grid`, what ``so.mean_square`` of a HalfCar uses when
no grid is given) for every output of ``HALF_CAR_OUTPUTS``, unweighted and
weighted (Wk on the m/s^2 outputs, Wd on seat_accel_x), speeds 1-40 m/s,
power-law roads of waviness 2-3, a family of designs (dynamic index 0.8-1.2,
corners of the front/rear spring 15-62 kN/m and damper 1-9 kNs/m box, no seat
and two compliant seats), against a converged reference evaluated WITHOUT
suspopt: the numba loop of ``half_car.py`` (one linear solve of the equations
of motion per node) on Gauss-Legendre panels of <= 0.01 in ln f and <= 0.5 rad
of delay phase, itself checked against a rule twice as fine.  Target: <= 1e-6
for every output.

Run ``python benchmarks/accuracy.py`` (``--quick`` for a seconds-long check;
``--part quarter`` or ``--part half`` for one section).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import baselines as B  # noqa: E402
import half_car as HB  # noqa: E402
from _results import write_section  # noqa: E402

NAME = "accuracy"
PNG = Path(__file__).with_name("accuracy.png")
F_MIN, F_MAX = 0.1, 50.0
METRICS = ("sprung_accel", "sprung_accel_wk", "travel", "tyre_force", "sprung_disp",
           "unsprung_disp")
WK_CORNERS_HZ = (0.4, 2.37, 3.35, 12.5)


def h2_python(p, w, metric):
    """|H(j w)|^2 [SI] of one metric, plain Python complex arithmetic (module docstring of
    baselines.py; Wk from ISO 2631-1 Annex A as in :func:`baselines.wk_magnitude_squared`)."""
    m_s, m_u, c_s, d_s, c_t, d_t = p
    s = 1j * w
    s2 = s * s
    P = c_s + d_s * s
    T = c_t + d_t * s
    delta = m_s * m_u * s2 * s2 + ((m_s + m_u) * P + m_s * T) * s2 + T * P
    if metric in ("sprung_accel", "sprung_accel_wk"):
        h = s2 * T * P / delta
    elif metric == "travel":
        h = m_s * s2 * T / delta
    elif metric == "tyre_force":
        h = s2 * T * (m_s * m_u * s2 + (m_s + m_u) * P) / delta
    elif metric == "sprung_disp":
        h = T * P / delta
    else:
        h = T * (m_s * s2 + P) / delta
    g = abs(h) ** 2
    if metric == "sprung_accel_wk":
        g *= _wk2_python(w)
    return g


def _wk2_python(w):
    w1, w2, w3, w4, w5, w6 = (2 * math.pi * f for f in (0.4, 100.0, 12.5, 12.5, 2.37, 3.35))
    p = 1j * w
    h = 1 / (1 + math.sqrt(2) * w1 / p + (w1 / p) ** 2)
    h /= 1 + math.sqrt(2) * p / w2 + (p / w2) ** 2
    h *= (1 + p / w3) / (1 + p / (0.63 * w4) + (p / w4) ** 2)
    h *= (1 + p / (0.91 * w5) + (p / w5) ** 2) / (1 + p / (0.91 * w6) + (p / w6) ** 2) \
        * (w5 / w6) ** 2
    return abs(h) ** 2


def resonances(p):
    """Natural and damped angular frequencies [rad/s] from the eigenvalues of A (Eq. 12)."""
    m_s, m_u, c_s, d_s, c_t, d_t = p
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1],
                  [-(c_t + c_s) / m_u, c_s / m_u, -(d_s + d_t) / m_u, d_s / m_u],
                  [c_s / m_s, -c_s / m_s, d_s / m_s, -d_s / m_s]])
    lam = np.linalg.eigvals(A)
    return sorted({float(abs(x)) for x in lam} | {float(abs(x.imag)) for x in lam
                                                   if abs(x.imag) > 0})


def reference_quad(p, road, speed, metric):
    """(mean square, quad's error estimate) over [F_MIN, F_MAX] by adaptive quadrature in ln w."""
    sev, wav = road
    lo, hi = math.log(2 * math.pi * F_MIN), math.log(2 * math.pi * F_MAX)
    pts = [math.log(w) for w in resonances(p)]
    if metric == "sprung_accel_wk":
        pts += [math.log(2 * math.pi * f) for f in WK_CORNERS_HZ]
    pts = sorted(x for x in pts if lo < x < hi)
    pre = speed ** (wav - 1.0) * sev

    def f(u):
        w = math.exp(u)
        return h2_python(p, w, metric) * pre * w ** (1.0 - wav)  # G(w) dw = G w du

    from scipy import integrate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        val, err = integrate.quad(f, lo, hi, points=pts, epsabs=0.0, epsrel=1e-13, limit=4000)
    return val, err


def reference_gl(params, road, speed, n_panels=2000, nodes=16):
    """Mean squares of all metrics by a 32 000-node Gauss-Legendre rule in ln w (numpy)."""
    x, wx = np.polynomial.legendre.leggauss(nodes)
    edges = np.linspace(math.log(2 * math.pi * F_MIN), math.log(2 * math.pi * F_MAX),
                        n_panels + 1)
    half, mid = 0.5 * np.diff(edges)[:, None], 0.5 * (edges[1:] + edges[:-1])[:, None]
    w = np.exp((mid + half * x).ravel())
    wts = (half * wx).ravel() * w * B.road_psd(w, road[0], road[1], speed)
    out = {}
    for k, p in enumerate(params):
        corner = dict(sprung_mass=p[0], unsprung_mass=p[1], tyre_stiffness=p[4],
                      tyre_damping=p[5])
        h2 = B.numpy_closed_form_h2(corner, p[2], p[3], w)
        s = 1j * w
        P, T = p[2] + p[3] * s, p[4] + p[5] * s
        delta = p[0] * p[1] * s**4 + ((p[0] + p[1]) * P + p[0] * T) * s**2 + T * P
        h2["sprung_accel_wk"] = h2["sprung_accel"] * B.wk_magnitude_squared(w / (2 * math.pi))
        h2["sprung_disp"] = np.abs(T * P / delta) ** 2
        h2["unsprung_disp"] = np.abs(T * (p[0] * s**2 + P) / delta) ** 2
        for m in METRICS:
            out[k, m] = float(h2[m] @ wts)
    return out


def rules(so, quick):
    """(family, label, FrequencyGrid) for every rule studied."""
    out = []
    combos = ([(4, 8), (8, 8), (16, 8), (8, 16), (16, 16)] if quick else
              [(p, n) for n in (4, 8, 12, 16) for p in (4, 8, 12, 16, 24, 32, 48, 64, 96)
               if p * n <= 1024])
    for panels, nodes in combos:
        out.append((f"gauss_log, {nodes} nodes/panel", f"gauss_log({panels}x{nodes})",
                    so.FrequencyGrid.gauss_log(F_MIN, F_MAX, panels, nodes)))
    dfs = (0.05, 0.01) if quick else (0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002)
    for df in dfs:
        out.append(("uniform (report's Riemann rule)", f"uniform(df={df:g})",
                    so.FrequencyGrid.uniform(F_MIN, F_MAX, df)))
    out.append(("default", "default()", so.FrequencyGrid.default(F_MIN, F_MAX)))
    return out


PLAIN = ("sprung_accel", "travel", "tyre_force", "sprung_disp", "unsprung_disp")


def _rule_alone(so, batch, road, v, grid) -> dict:
    """metric -> mean squares of the designs on ``grid``'s nodes alone (the quarter car's
    kernel, :func:`suspopt.spectra.kernel.mean_squares`: no resolution checks)."""
    import jax.numpy as jnp

    from suspopt._jax import float64
    from suspopt.spectra import kernel

    with float64():
        om, w = jnp.asarray(grid.omega), jnp.asarray(grid.weights)
        out = dict(zip(PLAIN, kernel.mean_squares(batch, road, v, om, w, PLAIN, None),
                       strict=True))
        out["sprung_accel_wk"] = kernel.mean_squares(batch, road, v, om, w, ("sprung_accel",),
                                                     "Wk")[0]
    return {k: np.asarray(x) for k, x in out.items()}


def _entry_point(so, batch, road, v, grid) -> dict:
    """metric -> mean squares by ``so.mean_square`` on ``grid`` (flagged designs refined)."""
    out = so.mean_square(batch, road, v, PLAIN, grid=grid)
    out["sprung_accel_wk"] = so.mean_square(batch, road, v, "sprung_accel", grid=grid,
                                            weighting="Wk")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes, a few seconds (a check)")
    ap.add_argument("--no-write", action="store_true", help="do not write RESULTS.md/PNG")
    ap.add_argument("--part", choices=("quarter", "half", "both"), default="both",
                    help="the quarter-car rule study, the half car's, or both (default)")
    args = ap.parse_args(argv)

    import suspopt as so

    rc = 0
    if args.part in ("half", "both"):
        rc = half_car_accuracy(so, args.quick, args.no_write)
    if args.part in ("quarter", "both"):
        rc = max(rc, quarter_car_accuracy(so, args))
    return rc


def quarter_car_accuracy(so, args):
    """The quarter-car section (module docstring, first part)."""
    car = so.reference_car()
    front, rear = car.corner("front"), car.corner("rear")
    base = (float(front.unsprung_mass), float(front.tyre_stiffness), float(front.tyre_damping))
    if args.quick:
        designs = [(float(front.sprung_mass), 15e3, 1e3), (float(front.sprung_mass), 62e3, 9e3)]
        speeds = [B.TASK2_SPEED]
    else:
        cs_ds = [(15e3, 1e3), (15e3, 9e3), (62e3, 1e3), (62e3, 9e3), (30.8e3, 4.5e3),
                 (45e3, 2e3), (25e3, 6.5e3)]
        designs = [(float(front.sprung_mass), c, d) for c, d in cs_ds] + \
                  [(float(rear.sprung_mass), c, d) for c, d in cs_ds[:4]]
        speeds = [5.0, 30.0]
    params = [(m_s, base[0], c, d, base[1], base[2]) for m_s, c, d in designs]
    roads = B.REFERENCE_ROADS
    print(f"accuracy: {len(params)} designs x {len(roads)} roads x {len(speeds)} speeds x "
          f"{len(METRICS)} metrics", flush=True)

    # ---- references
    t0 = time.perf_counter()
    ref, quad_err, cross = {}, 0.0, 0.0
    for rname, road in roads.items():
        for v in speeds:
            gl = reference_gl(params, road, v)
            for k, p in enumerate(params):
                for m in METRICS:
                    val, err = reference_quad(p, road, v, m)
                    ref[rname, v, k, m] = val
                    quad_err = max(quad_err, err / val)
                    cross = max(cross, abs(gl[k, m] - val) / val)
    t_ref = time.perf_counter() - t0
    print(f"  references in {t_ref:.1f} s: quad's own error estimate <= {quad_err:.1e}, "
          f"quad vs 32 000-node Gauss-Legendre <= {cross:.1e}", flush=True)

    # ---- rules: each alone (the kernel on its nodes), all designs at once; and the default
    # rule through so.mean_square (which re-integrates, on a refined rule, a design whose
    # resonances a rule cannot resolve to 1e-12: through it a coarse rule reads that rule's
    # error, not its own)
    batch = front.replace(sprung_mass=np.array([p[0] for p in params]),
                          spring_stiffness=np.array([p[2] for p in params]),
                          damping=np.array([p[3] for p in params]))
    table = []
    studied = rules(so, args.quick)
    studied.append(("entry point", "so.mean_square, default()", studied[-1][2]))
    for family, label, grid in studied:
        evaluate = _entry_point if family == "entry point" else _rule_alone
        worst, where = 0.0, None
        per_metric = dict.fromkeys(METRICS, 0.0)
        for rname, (sev, wav) in roads.items():
            road = so.PowerLawRoad(severity=sev, waviness=wav)
            for v in speeds:
                plain = evaluate(so, batch, road, v, grid)
                for m in METRICS:
                    for k in range(len(params)):
                        e = abs(float(plain[m][k]) - ref[rname, v, k, m]) / ref[rname, v, k, m]
                        per_metric[m] = max(per_metric[m], e)
                        if e > worst:
                            worst, where = e, (m, rname, v, params[k])
        table.append(dict(family=family, label=label, nodes=grid.size, worst=worst, where=where,
                          per_metric=per_metric))
        print(f"  {label:<24s} {grid.size:6d} nodes  worst {worst:.2e}  ({where[0]}, "
              f"{where[1]}, c_s {where[3][2]:g}, d_s {where[3][3]:g})", flush=True)

    default = next(r for r in table if r["family"] == "default")
    entry = next(r for r in table if r["family"] == "entry point")
    report = next((r for r in table if r["label"] == "uniform(df=0.01)"), None)
    ok_nodes, ok_err = default["nodes"] <= 256, default["worst"] <= 1e-8

    # ---- plot
    if not args.no_write:
        _plot(table, cross)

    lines = []
    if args.quick:
        lines.append("**QUICK CHECK (`--quick`): reduced sizes, not a benchmark.**\n")
    lines += [
        f"Worst relative error of the mean square over {len(params)} designs "
        f"(m_s, c_s [N/m], d_s [Ns/m]: {', '.join(f'({a:g}, {b:g}, {c:g})' for a, b, c in designs)}"
        "; "
        f"m_u {base[0]:g} kg, c_t {base[1]:g} N/m), the roads {', '.join(roads)}, speeds "
        f"{', '.join(f'{v:g}' for v in speeds)} m/s and the metrics {', '.join(METRICS)}, "
        f"band {F_MIN:g}-{F_MAX:g} Hz. Reference: scipy.integrate.quad in ln omega (epsrel "
        f"1e-13, breakpoints at the resonances and Wk corners); its own error estimate "
        f"<= {quad_err:.1e}, and it agrees with a 32 000-node Gauss-Legendre rule to "
        f"{cross:.1e} — errors below that are not resolved. Each rule is evaluated alone "
        "(the quarter car's kernel on its nodes, `spectra.kernel.mean_squares`); the last row "
        "is `so.mean_square` on the default rule, which re-integrates on a refined rule the "
        "designs whose resonances the rule cannot resolve to 1e-12 (so through it a coarser "
        "rule would read the refined rule's error, not its own).",
        "",
        "| rule | nodes | worst rel. error | where (metric, road) | "
        + " | ".join(METRICS) + " |",
        "| --- | ---: | ---: | --- | " + " | ".join("---:" for _ in METRICS) + " |",
    ]
    order = list(dict.fromkeys(r["family"] for r in table))
    for r in sorted(table, key=lambda r: (order.index(r["family"]), r["nodes"])):
        lines.append(f"| {r['label']} | {r['nodes']} | {r['worst']:.1e} | {r['where'][0]}, "
                     f"{r['where'][1]} | "
                     + " | ".join(f"{r['per_metric'][m]:.0e}" for m in METRICS) + " |")
    lines += ["", "| target | measured | verdict |", "| --- | ---: | --- |",
              f"| default rule has <= 256 nodes | {default['nodes']} | {B.verdict(ok_nodes)} |",
              f"| default rule worst error <= 1e-8 | {default['worst']:.1e} | "
              f"{B.verdict(ok_err)} |",
              f"| `so.mean_square` on the default rule worst error <= 1e-8 | "
              f"{entry['worst']:.1e} | {B.verdict(entry['worst'] <= 1e-8)} |"]
    if report is not None:
        lines.append(f"| (info) the report's rule (4991 nodes) | {report['worst']:.1e} | — |")
    lines += ["", "![accuracy against node count](accuracy.png)"]
    body = "\n".join(lines)
    print(body)
    if not args.no_write:
        write_section(NAME, "Quadrature accuracy against node count", body)
    return 0


# --------------------------------------------------------------------------- half car
HALF_OUTPUTS_W = {"heave_accel": "Wk", "front_body_accel": "Wk", "rear_body_accel": "Wk",
                  "seat_accel_z": "Wk", "seat_accel_x": "Wd"}
#: (front spring [N/m], front damper [Ns/m], rear spring, rear damper): the reference and
#: corners of the 15-62 kN/m x 1-9 kNs/m box, equal and crossed front/rear.
HALF_COMBOS = ((30800.0, 4500.0, 29900.0, 3500.0), (15e3, 1e3, 15e3, 1e3), (62e3, 1e3, 62e3, 1e3),
               (15e3, 9e3, 15e3, 9e3), (62e3, 9e3, 62e3, 9e3), (15e3, 1e3, 62e3, 9e3),
               (62e3, 9e3, 15e3, 1e3), (62e3, 1e3, 15e3, 9e3))
#: Two compliant seats: a car seat (80 kg, 4 Hz, damping ratio 0.25) and a lightly damped
#: suspension seat near the front axle (100 kg, 1.5 Hz, ratio 0.15).
HALF_SEATS = (dict(mass=80.0, f=4.0, zeta=0.25, position=0.3, height=0.6),
              dict(mass=100.0, f=1.5, zeta=0.15, position=0.8, height=1.0))


def half_car_family(so, quick):
    """{family: (HalfCar batch (n,), labels)}: "no seat" and "seat" (both seats)."""
    car = so.reference_car()
    hc = car.half_car()
    m, a, b = car.total_sprung_mass, car.cog_to_front_axle, car.cog_to_rear_axle
    combos = HALF_COMBOS[:3] if quick else HALF_COMBOS
    indices = (1.0,) if quick else (0.8, 1.0, 1.2)
    seats = HALF_SEATS[:1] if quick else HALF_SEATS
    rows = [(di, c) for di in indices for c in combos]
    fields = dict(pitch_inertia=np.array([di * m * a * b for di, _ in rows]),
                  **{f: np.array([c[j] for _, c in rows]) for j, f in enumerate(
                      ("front_spring_stiffness", "front_damping", "rear_spring_stiffness",
                       "rear_damping"))})
    labels = [f"DI {di:g}, k_f/c_f/k_r/c_r {c[0]:g}/{c[1]:g}/{c[2]:g}/{c[3]:g}" for di, c in rows]
    out = {"no seat": (hc.replace(**fields), labels)}
    seat = {k: np.repeat([s_[k] for s_ in seats], len(rows)) for k in ("mass", "position",
                                                                        "height")}
    om_s = np.repeat([2 * math.pi * s_["f"] for s_ in seats], len(rows))
    zeta = np.repeat([s_["zeta"] for s_ in seats], len(rows))
    seated = hc.replace(**{f: np.tile(v, len(seats)) for f, v in fields.items()},
                        seat_mass=seat["mass"], seat_stiffness=seat["mass"] * om_s ** 2,
                        seat_damping=2 * zeta * seat["mass"] * om_s,
                        seat_position=seat["position"], seat_height=seat["height"])
    out["seat"] = (seated, [f"{s_['f']:g} Hz seat, {lab}" for s_ in seats for lab in labels])
    return out


def _half_metrics(hc):
    outs = [o for o in HB.OUTPUTS if hc.seat_kind != "none" or not o.startswith("seat")]
    return [(o, None) for o in outs] + [(o, w) for o, w in HALF_OUTPUTS_W.items() if o in outs]


def half_reference(hc, metrics, speed, wavinesses, phase=0.5, du=0.01):
    """Mean squares (waviness, design, metric) on the dense rule by the numba loop (severity 1)."""
    tau = float(np.max(hc.wheelbase)) / speed
    om, wt = HB.dense_rule(tau, phase=phase, du=du)
    q = np.concatenate([HB.weight_rows(metrics, om, wt, speed, 1.0, w) for w in wavinesses])
    idx = np.tile([HB.OUTPUTS.index(o) for o, _ in metrics], len(wavinesses)).astype(np.int64)
    params = HB.batch_params(hc)
    out = np.empty((params.shape[0], q.shape[0]))
    HB._numba_kernels()["parallel"](params, HB.SEAT_KINDS[hc.seat_kind], om, q, idx, tau, out)
    return out.reshape(params.shape[0], len(wavinesses), len(metrics)).transpose(1, 0, 2), om.size


def half_suspopt(so, hc, metrics, speed, wavinesses, grid=None):
    """Mean squares (waviness, design, metric) by so.mean_square (default rule for grid None)."""
    road = so.PowerLawRoad(severity=1.0, waviness=np.asarray(wavinesses)[:, None])
    plain = [o for o, w in metrics if w is None]
    weighted = {o: w for o, w in metrics if w is not None}
    ms = so.mean_square(hc, road, speed, tuple(plain), grid=grid)
    msw = so.mean_square(hc, road, speed, tuple(weighted), grid=grid, weighting=weighted)
    return np.stack([ms[o] if w is None else msw[o] for o, w in metrics], axis=-1)


def half_car_accuracy(so, quick, no_write):
    """The half car's default rule against the converged reference (module docstring)."""
    speeds = ([1.0, 5.5, 40.0] if quick else
              sorted(set(np.round(np.geomspace(1.0, 40.0, 29), 4)) | {5.26, 5.5, 22.2222}))
    wav = [2.0, 3.0] if quick else [2.0, 2.25, 2.5, 2.75, 3.0]
    fams = half_car_family(so, quick)
    worst = {}  # (output, weighting) -> (err, speed, waviness, label)
    per_speed = []
    t0 = time.perf_counter()
    L = float(so.reference_car().half_car().wheelbase)
    for v in speeds:
        nodes = so.half_car_grid(v, L).size
        w_speed = (0.0, None)
        for fam, (hc, labels) in fams.items():
            metrics = _half_metrics(hc)
            ref, _ = half_reference(hc, metrics, v, wav)
            got = half_suspopt(so, hc, metrics, v, wav)
            err = np.abs(got - ref) / ref
            for j, (o, w) in enumerate(metrics):
                i_w, i_d = np.unravel_index(np.argmax(err[..., j]), err.shape[:2])
                e = float(err[i_w, i_d, j])
                if e > worst.get((o, w), (-1.0,))[0]:
                    worst[o, w] = (e, v, wav[i_w], f"{fam}: {labels[i_d]}")
                if e > w_speed[0]:
                    w_speed = (e, o if w is None else f"{o} ({w})")
        per_speed.append((v, nodes, *w_speed))
        print(f"  half car {v:7.3f} m/s  {nodes:5d} nodes  worst {w_speed[0]:.1e} ({w_speed[1]})",
              flush=True)
    t_run = time.perf_counter() - t0

    # the reference converged: against a rule twice as fine; suspopt's integrand = numba's
    conv, same = 0.0, 0.0
    for v in ([1.0] if quick else [1.0, 5.5, 40.0]):
        for hc, _ in fams.values():
            metrics = _half_metrics(hc)
            ref, _ = half_reference(hc, metrics, v, wav)
            fine, _ = half_reference(hc, metrics, v, wav, phase=0.25, du=0.005)
            conv = max(conv, float(np.max(np.abs(ref - fine) / fine)))
            if v == 1.0:
                om, wt = HB.dense_rule(float(np.max(hc.wheelbase)) / v)
                grid = so.FrequencyGrid(om / (2 * np.pi), wt, band=(HB.F_MIN, HB.F_MAX))
                mine = half_suspopt(so, hc, metrics, v, wav, grid)
                same = max(same, float(np.max(np.abs(mine - ref) / ref)))
    print(f"  reference vs a rule twice as fine: {conv:.1e}; suspopt vs numba on the dense "
          f"rule: {same:.1e} ({t_run:.0f} s)", flush=True)
    overall = max(worst.values())
    ok = overall[0] <= 1e-6
    n_designs = {f: math.prod(hc.shape) for f, (hc, _) in fams.items()}
    lines = ["**QUICK CHECK (`--quick`): reduced sizes, not a benchmark.**\n"] if quick else []
    lines += [
        "Relative error of the mean square by the half car's default rule "
        "(`so.mean_square(hc, road, v, output)` with no grid: `half_car_grid(v, L)`, 0.1-50 Hz) "
        f"against a converged reference, for every output, unweighted and weighted (Wk on "
        f"heave/front/rear body and seat_accel_z, Wd on seat_accel_x), {len(speeds)} speeds "
        f"{speeds[0]:g}-{speeds[-1]:g} m/s (log-spaced, plus 5.26, 5.5 and 22.22), power-law "
        f"roads of waviness {', '.join(f'{w:g}' for w in wav)}, designs: the reference half "
        f"car and the corners of the spring 15-62 kN/m x damper 1-9 kNs/m box (front and rear, "
        f"equal and crossed) at dynamic index {'1' if quick else '0.8, 1, 1.2'}, without a seat "
        f"({n_designs['no seat']} designs) and with "
        + ("a 4 Hz seat" if quick else "a 4 Hz car seat (80 kg, ratio 0.25, x = 0.3 m) and a "
           "1.5 Hz suspension seat (100 kg, ratio 0.15, x = 0.8 m)")
        + f" ({n_designs['seat']} designs). Reference: the numba loop of `half_car.py` (one "
        "linear solve of the equations of motion per node, written without suspopt) on "
        "Gauss-Legendre panels of <= 0.01 in ln f and <= 0.5 rad of delay phase; it agrees "
        f"with a rule twice as fine to {conv:.1e}, and suspopt's integrand on the same dense "
        f"rule agrees with it to {same:.1e}.", "",
        "| output | weighting | worst rel. error | speed [m/s] | waviness | design |",
        "| --- | --- | ---: | ---: | ---: | --- |"]
    for (o, w), (e, v, wv, lab) in worst.items():
        lines.append(f"| {o} | {w or '—'} | {e:.1e} | {v:g} | {wv:g} | {lab} |")
    lines += ["", "Worst error at each speed (all outputs, roads, designs) and the rule's size:",
              "", "| speed [m/s] | nodes | worst rel. error | output |",
              "| ---: | ---: | ---: | --- |"]
    lines += [f"| {v:g} | {n} | {e:.1e} | {o} |" for v, n, e, o in per_speed]
    lines += ["", "| target | measured | verdict |", "| --- | ---: | --- |",
              f"| half-car default rule <= 1e-6 for every output, 1-40 m/s, 2 <= w <= 3 | "
              f"{overall[0]:.1e} ({overall[3]}, {overall[1]:g} m/s, w {overall[2]:g}) | "
              f"{B.verdict(ok)} |"]
    body = "\n".join(lines)
    print(body)
    if not no_write:
        write_section("half_car_accuracy", "Half-car default rule: accuracy over speed, road "
                      "and output", body)
    return 0 if ok else 1


def _plot(table, floor):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.0), dpi=120)
    families = [f for f in dict.fromkeys(r["family"] for r in table)
                if f not in ("default", "entry point")]
    markers = dict(zip(families, "osD^v<>", strict=False))
    for fam in families:
        rs = sorted((r for r in table if r["family"] == fam), key=lambda r: r["nodes"])
        ax.loglog([r["nodes"] for r in rs], [max(r["worst"], 1e-17) for r in rs],
                  marker=markers[fam], ms=4, lw=1.2, label=fam,
                  ls="--" if fam.startswith("uniform") else "-")
    d = next(r for r in table if r["family"] == "default")
    ax.loglog([d["nodes"]], [max(d["worst"], 1e-17)], marker="*", ms=16, color="crimson",
              ls="none", label=f"default() ({d['nodes']} nodes): {d['worst']:.1e}", zorder=5)
    ax.axhline(1e-8, color="k", lw=0.8, ls=":")
    ax.text(ax.get_xlim()[0] * 1.15, 1.4e-8, "target 1e-8", fontsize=8)
    ax.axhspan(1e-17, max(floor, 1e-16), color="0.85", zorder=0,
               label=f"below the references' agreement ({floor:.0e})")
    ax.axvline(4991, color="0.5", lw=0.8, ls="-.")
    ax.text(4991 * 1.05, ax.get_ylim()[1] / 30, "report's rule\n4991 nodes", fontsize=8,
            color="0.3")
    ax.set_xlabel("quadrature nodes over 0.1-50 Hz")
    ax.set_ylabel("worst relative error of the mean square")
    ax.set_title("Quadrature accuracy (all outputs, Wk, 3 roads, design family)", fontsize=10)
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=7.5, loc="lower right", framealpha=0.95)
    fig.tight_layout()
    fig.savefig(PNG)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
