"""Benchmark: a half-car sweep of 2916 designs, suspopt vs python-control vs a numba loop.

The reference vehicle's half car (``so.reference_car().half_car()``: dynamic
index 1, no seat; the reference vehicle states no seat) and the same car with a
typical compliant driver's seat (80 kg, 4 Hz, damping ratio 0.25, 0.3 m ahead of
the centre of gravity, 0.6 m above the pitch axis; the values of
tests/test_polynomial_spectral.py), 6 front spring x 9 front damper x 6 rear
spring x 9 rear damper = 2916 designs (springs 0.5-2 x the reference's, the
report's Task 2.2 factors; dampers 1-9 kNs/m), Task 2 road (severity 10e-6,
waviness 2.5) at 80 km/h, the rms of every output the car has (the seat's also
Wk / Wd weighted):

(a) python-control per design: ``control.ss`` of
    :func:`suspopt.models.half_car_modes.half_car_state_space` (inputs: the road under
    the front and the rear axle), ``frequency_response`` on the converged
    rule, the rear column times e^{-j omega L / v} added to the front column
    (a state space has no delay); timed on a subset and scaled per design;
(b) a hand-written numba loop over designs and nodes: the equations of motion
    (M, C, K written here from the Lagrangian, independent of suspopt), one
    complex linear solve (Z x = f, Gaussian elimination with partial pivoting)
    per node with the delayed rear forcing in f, on the converged rule and,
    for the kernel-against-kernel figure, on suspopt's own rule; serial and
    ``parallel=True``, timed after compilation;
(c) ``so.sweep`` on its default rule (the sweep plan's: :func:`suspopt.half_car_grid`
    graded at the box's resonances, :func:`suspopt.spectra.delay_moments.sweep_rule`), warm
    (best of several calls after the first) and the first call's compile time.

The converged rule: Gauss-Legendre (16 nodes) on P equal panels in ln f over
0.1-50 Hz, P the smallest of a list for which that rule and every finer one in
the list agree with a dense reference (16 nodes on panels of <= 0.01 in ln f and
<= 0.5 rad of delay phase, the reference of tests/test_polynomial_spectral.py) to
1e-9 on a sample of designs (it is converged: 1000x below the 1e-6 asked of
suspopt).  Checks before timing: numba vs python-control on the converged rule
and numba vs suspopt on suspopt's rule (1e-9 each).  Target (issue 10): the warm
sweep no slower than the compiled loop (the faster build) on the converged
rule, values within 1e-6 of it.

Run ``python benchmarks/half_car.py`` (``--quick`` for a check of a few seconds
plus compilation; ``--no-seat`` for the car without a seat only).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import baselines as B  # noqa: E402
from _results import write_section  # noqa: E402

NAME = "half_car"
F_MIN, F_MAX = 0.1, 50.0
SPEED = 80.0 / 3.6  # [m/s]
SEVERITY, WAVINESS = 10e-6, 2.5
SPRING_FACTORS = np.array([0.5, 0.75, 1.0, 1.25, 1.5, 2.0])
DAMPING = np.arange(1000.0, 9000.0 + 1e-9, 1000.0)  # 9 values [Ns/m]
#: A typical compliant seat: 80 kg at 4 Hz, damping ratio 0.25 (models.seat's typical values).
SEAT = dict(mass=80.0, stiffness=80.0 * (2 * math.pi * 4.0) ** 2,
            damping=0.5 * 80.0 * 2 * math.pi * 4.0, position=0.3, height=0.6)
SEAT_WEIGHTING = {"seat_accel_z": "Wk", "seat_accel_x": "Wd"}
#: Output order of the numba kernel (and of python-control's C rows).
OUTPUTS = ("heave_accel", "pitch_accel", "front_body_accel", "rear_body_accel", "front_travel",
           "rear_travel", "front_tyre_force", "rear_tyre_force", "seat_accel_z", "seat_accel_x")
#: HalfCar fields in the numba kernel's parameter columns.
FIELDS = ("sprung_mass", "pitch_inertia", "cog_to_front_axle", "cog_to_rear_axle",
          "front_unsprung_mass", "rear_unsprung_mass", "front_spring_stiffness",
          "rear_spring_stiffness", "front_damping", "rear_damping", "front_tyre_stiffness",
          "rear_tyre_stiffness", "front_tyre_damping", "rear_tyre_damping", "seat_mass",
          "seat_stiffness", "seat_damping", "seat_position", "seat_height")
SEAT_KINDS = {"none": 0, "rigid": 1, "compliant": 2}
PANEL_CANDIDATES = (8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256)
CONVERGED = 1e-9  # a rule is "converged" when within this of the dense reference
TOL_VALUES = 1e-6  # the sweep's values against the brute force on the converged rule
TOL_SAME = 1e-9  # methods on the same rule


# --------------------------------------------------------------------------- rules
def gauss_log_rule(panels, nodes=16, f_min=F_MIN, f_max=F_MAX):
    """(omega [rad/s], weights [rad/s]): Gauss-Legendre on equal panels in ln omega."""
    x, wx = np.polynomial.legendre.leggauss(nodes)
    edges = np.linspace(math.log(2 * math.pi * f_min), math.log(2 * math.pi * f_max),
                        panels + 1)
    half, mid = 0.5 * np.diff(edges)[:, None], 0.5 * (edges[1:] + edges[:-1])[:, None]
    omega = np.exp((mid + half * x).ravel())
    return omega, (half * wx).ravel() * omega


def dense_rule(tau, phase=0.5, du=0.01, nodes=16, f_min=F_MIN, f_max=F_MAX):
    """(omega, weights): Gauss-Legendre on panels of <= ``du`` in ln f and <= ``phase`` rad
    of omega tau (the converged reference of tests/test_polynomial_spectral.py)."""
    lo, hi = math.log(2 * math.pi * f_min), math.log(2 * math.pi * f_max)
    u = np.linspace(lo, hi, math.ceil((hi - lo) / du) + 1)
    cuts = []
    for u0, u1 in zip(u[:-1], u[1:], strict=True):
        w0, w1 = math.exp(u0), math.exp(u1)
        n = max(1, math.ceil(tau * (w1 - w0) / phase))
        cuts.append(np.log(np.linspace(w0, w1, n + 1))[:-1])
    cuts = np.concatenate(cuts + [u[-1:]])
    x, wx = np.polynomial.legendre.leggauss(nodes)
    half, mid = 0.5 * np.diff(cuts)[:, None], 0.5 * (cuts[1:] + cuts[:-1])[:, None]
    omega = np.exp((mid + half * x).ravel())
    return omega, (half * wx).ravel() * omega


def wd_magnitude_squared(f_hz):
    """|Wd(j 2 pi f)|^2, written here from ISO 2631-1 Annex A (independent of suspopt).

    Wd = H_h H_l H_t with p = j omega, f1 = 0.4, f2 = 100, f3 = f4 = 2 Hz, Q4 = 0.63
    (Table A.2; no upward step): H_h = 1/(1 + sqrt2 w1/p + (w1/p)^2),
    H_l = 1/(1 + sqrt2 p/w2 + (p/w2)^2), H_t = (1 + p/w3)/(1 + p/(Q4 w4) + (p/w4)^2).
    """
    w1, w2, w3, w4 = (2 * np.pi * f for f in (0.4, 100.0, 2.0, 2.0))
    p = 2j * np.pi * np.asarray(f_hz, dtype=float)
    h = 1 / (1 + np.sqrt(2) * w1 / p + (w1 / p) ** 2)
    h = h / (1 + np.sqrt(2) * p / w2 + (p / w2) ** 2)
    h = h * (1 + p / w3) / (1 + p / (0.63 * w4) + (p / w4) ** 2)
    return np.abs(h) ** 2


def weight_rows(metrics, omega, weights, speed, severity=SEVERITY, waviness=WAVINESS):
    """Q (metrics, N) = G_zr(omega; v) |W(omega)|^2 w per metric (output, weighting)."""
    g = B.road_psd(omega, severity, waviness, speed) * weights
    f = omega / (2 * np.pi)
    table = {None: 1.0, "Wk": B.wk_magnitude_squared(f), "Wd": wd_magnitude_squared(f)}
    return np.array([g * table[w] for _, w in metrics])


# --------------------------------------------------------------------------- numba loop
_KERNELS = {}


def _numba_kernels():
    """Compile (once) the brute-force kernel, serial and ``parallel=True``.

    Per design: M, C, K of q = [z, theta, z_uf, z_ur (, z_seat)] from the energies
    (axle springs 2k with elongation g = [-1, -a, 1, 0] and [-1, b, 0, 1], tyres 2k_t
    on z_u, seat spring k_s with g = [-1, -p, 0, 0, 1]; M = diag(M, I, 2m_uf, 2m_ur
    (, m_seat)), a rigid seat adds m_seat h h^T, h = [1, p, 0, 0]).  Per node:
    Z = K - omega^2 M + j omega C, f = 2 T_f e_2 + 2 T_r e^{-j omega tau} e_3, solve
    Z x = f (partial pivoting), the outputs from x, |y|^2 Q accumulated.
    """
    if _KERNELS:
        return _KERNELS
    import numba

    def kernel(params, kind, omega, q, metric_out, tau, out):
        nd, nm, nn = params.shape[0], q.shape[0], omega.shape[0]
        n = 5 if kind == 2 else 4
        for k in numba.prange(nd):
            p = params[k]
            m_b, inertia, a, b = p[0], p[1], p[2], p[3]
            kf, kr, cf, cr = 2 * p[6], 2 * p[7], 2 * p[8], 2 * p[9]
            ktf, ktr, ctf, ctr = 2 * p[10], 2 * p[11], 2 * p[12], 2 * p[13]
            ms, ks, cs, ps, hs = p[14], p[15], p[16], p[17], p[18]
            mm = np.zeros((n, n))
            kk = np.zeros((n, n))
            cc = np.zeros((n, n))
            mm[0, 0], mm[1, 1], mm[2, 2], mm[3, 3] = m_b, inertia, 2 * p[4], 2 * p[5]
            g = np.zeros(n)
            for e in range(5 if kind == 2 else 4):
                g[:] = 0.0
                if e == 0:
                    g[0], g[1], g[2], ke, ce = -1.0, -a, 1.0, kf, cf
                elif e == 1:
                    g[0], g[1], g[3], ke, ce = -1.0, b, 1.0, kr, cr
                elif e == 2:
                    g[2], ke, ce = 1.0, ktf, ctf
                elif e == 3:
                    g[3], ke, ce = 1.0, ktr, ctr
                else:
                    g[0], g[1], g[4], ke, ce = -1.0, -ps, 1.0, ks, cs
                for i in range(n):
                    for j in range(n):
                        kk[i, j] += ke * g[i] * g[j]
                        cc[i, j] += ce * g[i] * g[j]
            if kind == 1:
                h = np.array([1.0, ps, 0.0, 0.0])
                for i in range(4):
                    for j in range(4):
                        mm[i, j] += ms * h[i] * h[j]
            elif kind == 2:
                mm[4, 4] = ms
            z = np.empty((n, n), dtype=np.complex128)
            x = np.empty(n, dtype=np.complex128)
            y = np.empty(10, dtype=np.complex128)
            acc = np.zeros(nm)
            for i in range(nn):
                w = omega[i]
                w2 = w * w
                for r in range(n):
                    for c in range(n):
                        z[r, c] = complex(kk[r, c] - w2 * mm[r, c], w * cc[r, c])
                    x[r] = 0.0
                delay = complex(math.cos(w * tau), -math.sin(w * tau))
                tf = complex(ktf, w * ctf)
                tr = complex(ktr, w * ctr) * delay
                x[2], x[3] = tf, tr
                # Gaussian elimination with partial pivoting
                for c in range(n):
                    piv = c
                    best = z[c, c].real ** 2 + z[c, c].imag ** 2
                    for r in range(c + 1, n):
                        mag = z[r, c].real ** 2 + z[r, c].imag ** 2
                        if mag > best:
                            piv, best = r, mag
                    if piv != c:
                        for cc2 in range(c, n):
                            z[c, cc2], z[piv, cc2] = z[piv, cc2], z[c, cc2]
                        x[c], x[piv] = x[piv], x[c]
                    inv = 1.0 / z[c, c]
                    for r in range(c + 1, n):
                        fac = z[r, c] * inv
                        if fac != 0:
                            for cc2 in range(c + 1, n):
                                z[r, cc2] -= fac * z[c, cc2]
                            x[r] -= fac * x[c]
                for r in range(n - 1, -1, -1):
                    s = x[r]
                    for c in range(r + 1, n):
                        s -= z[r, c] * x[c]
                    x[r] = s / z[r, r]
                # outputs (per wheel tyre forces T (road - z_u); travel z_u - body)
                y[0] = -w2 * x[0]
                y[1] = -w2 * x[1]
                y[2] = -w2 * (x[0] + a * x[1])
                y[3] = -w2 * (x[0] - b * x[1])
                y[4] = x[2] - x[0] - a * x[1]
                y[5] = x[3] - x[0] + b * x[1]
                y[6] = 0.5 * tf * (1.0 - x[2])
                y[7] = 0.5 * complex(ktr, w * ctr) * (delay - x[3])
                if kind == 2:
                    y[8] = -w2 * x[4]
                else:
                    y[8] = -w2 * (x[0] + ps * x[1])
                y[9] = -w2 * hs * x[1]
                for m in range(nm):
                    v = y[metric_out[m]]
                    acc[m] += (v.real * v.real + v.imag * v.imag) * q[m, i]
            for m in range(nm):
                out[k, m] = acc[m]

    _KERNELS["serial"] = numba.njit(kernel, fastmath=True, error_model="numpy")
    _KERNELS["parallel"] = numba.njit(kernel, fastmath=True, parallel=True,
                                      error_model="numpy")
    return _KERNELS


def design_params(hc, axes):
    """(designs, len(FIELDS)) float array: ``hc`` with ``axes`` on their product grid
    (first axis slowest, the order of so.sweep's rows); absent seat fields 0."""
    mesh = np.meshgrid(*axes.values(), indexing="ij")
    n = mesh[0].size
    cols = []
    for f in FIELDS:
        if f in axes:
            cols.append(mesh[list(axes).index(f)].ravel())
        else:
            v = getattr(hc, f)
            cols.append(np.full(n, 0.0 if v is None else float(v)))
    return np.ascontiguousarray(np.stack(cols, axis=1))


def batch_params(hc):
    """(designs, len(FIELDS)) float array of a HalfCar batch (fields broadcast, flattened)."""
    n = math.prod(hc.shape)
    return np.ascontiguousarray(np.stack(
        [np.zeros(n) if getattr(hc, f) is None else
         np.broadcast_to(np.asarray(getattr(hc, f), dtype=float), hc.shape).reshape(-1)
         for f in FIELDS], axis=1))


def numba_rms(params, kind, omega, q, metrics, tau, parallel=False):
    """rms (designs, metrics) by the numba loop; ``q`` from :func:`weight_rows`."""
    k = _numba_kernels()["parallel" if parallel else "serial"]
    out = np.empty((params.shape[0], len(metrics)))
    idx = np.array([OUTPUTS.index(o) for o, _ in metrics], dtype=np.int64)
    k(params, SEAT_KINDS[kind], np.ascontiguousarray(omega), np.ascontiguousarray(q), idx,
      float(tau), out)
    return np.sqrt(out)


# --------------------------------------------------------------------------- python-control
def control_rms(hc, params, designs, omega, q, metrics, tau):
    """rms (len(designs), metrics) by python-control per design (module docstring, (a))."""
    import control

    from suspopt.models.half_car_modes import half_car_state_space

    outs = list(dict.fromkeys(o for o, _ in metrics))
    delay = np.exp(-1j * omega * tau)
    res = np.empty((len(designs), len(metrics)))
    for r, d in enumerate(designs):
        one = hc.replace(**{f: params[d, j] for j, f in enumerate(FIELDS)
                            if getattr(hc, f) is not None})
        A, Bm, C, D = half_car_state_space(one)
        sys_ = control.ss(A, Bm, np.vstack([C[o] for o in outs]), np.vstack([D[o] for o in outs]))
        h = np.asarray(control.frequency_response(sys_, omega).frdata)  # (outs, 2, N)
        h = h[:, 0, :] + h[:, 1, :] * delay
        h2 = np.abs(h) ** 2
        res[r] = [h2[outs.index(o)] @ q[m] for m, (o, _) in enumerate(metrics)]
    return np.sqrt(res)


# --------------------------------------------------------------------------- one variant
def converged_rule(params, kind, metrics, tau, sample):
    """(panels, omega, weights, table) of the converged Gauss-log rule (module docstring)."""
    om_ref, w_ref = dense_rule(tau)
    ref = numba_rms(params[sample], kind, om_ref, weight_rows(metrics, om_ref, w_ref, SPEED),
                    metrics, tau, parallel=True)
    errs = {}
    for panels in PANEL_CANDIDATES:
        om, wt = gauss_log_rule(panels)
        got = numba_rms(params[sample], kind, om, weight_rows(metrics, om, wt, SPEED), metrics,
                        tau, parallel=True)
        errs[panels] = float(np.max(np.abs(got ** 2 - ref ** 2) / ref ** 2))  # mean squares
    ok = [p for p in PANEL_CANDIDATES if all(errs[q] <= CONVERGED for q in PANEL_CANDIDATES
                                               if q >= p)]
    panels = ok[0] if ok else PANEL_CANDIDATES[-1]
    om, wt = gauss_log_rule(panels)
    return panels, om, wt, dict(errs=errs, dense_nodes=om_ref.size)


def run_variant(so, hc, label, axes, weighting, n_control, min_total):
    """Time one car (no seat / with a seat); returns a dict of figures."""
    kind = hc.seat_kind
    outputs = tuple(o for o in OUTPUTS if kind != "none" or not o.startswith("seat"))
    metrics = tuple((o, None) for o in outputs) + tuple(
        (o, w) for o, w in (weighting or {}).items())
    cols = [f"{o}_rms" if w is None else f"{o}_{w.lower()}_rms" for o, w in metrics]
    n = math.prod(v.size for v in axes.values())
    tau = float(hc.wheelbase) / SPEED
    road = so.PowerLawRoad(severity=SEVERITY, waviness=WAVINESS)
    print(f"half car {label}: {n} designs, {len(metrics)} metrics", flush=True)

    def sweep():
        return so.sweep(hc, road=road, speed=SPEED, output=outputs, weighting=weighting,
                        progress=False, **axes)

    t0 = time.perf_counter()
    df = sweep()
    first = time.perf_counter() - t0
    best, med, k = B.best_time(sweep, min_total=min_total, max_repeats=20)
    s_vals = np.stack([df[c].to_numpy() for c in cols], axis=1)
    params = design_params(hc, axes)
    order_ok = all(np.array_equal(df[f].to_numpy(), params[:, FIELDS.index(f)]) for f in axes)
    from suspopt.sweeps.linear import linear_sweep_plan
    g = linear_sweep_plan(hc, road, SPEED, output=outputs, weighting=weighting, **axes).grid
    om_s, wt_s = np.asarray(g.omega), np.asarray(g.weights)
    print(f"  so.sweep first call {first:.2f} s, warm {B.fmt_s(best)} (best of {k}); rule "
          f"{g.size} nodes", flush=True)

    sample = np.unique(np.linspace(0, n - 1, min(n, 64)).round().astype(int))
    panels, om_c, wt_c, conv = converged_rule(params, kind, metrics, tau, sample)
    q_c, q_s = weight_rows(metrics, om_c, wt_c, SPEED), weight_rows(metrics, om_s, wt_s, SPEED)
    print(f"  converged rule: Gauss-log {panels}x16 = {om_c.size} nodes; errors vs the dense "
          f"{conv['dense_nodes']}-node rule: "
          + ", ".join(f"{p}: {e:.0e}" for p, e in conv["errs"].items()), flush=True)

    rows = {}
    compile_s = {}
    for rule, om, q in (("converged", om_c, q_c), ("suspopt's", om_s, q_s)):
        for par in (False, True):
            name = f"numba loop, {'parallel' if par else 'serial'}, {rule} rule"
            t0 = time.perf_counter()
            vals = numba_rms(params, kind, om, q, metrics, tau, parallel=par)
            compile_s[name] = time.perf_counter() - t0
            b, m_, kk = B.best_time(lambda o=om, qq=q, p=par: numba_rms(params, kind, o, qq,
                                                                         metrics, tau, p),
                                    min_total=min_total, max_repeats=10)
            rows[name] = dict(time=b, median=m_, repeats=kk, nodes=om.size, vals=vals,
                              measured=n)
            print(f"  {name}: {B.fmt_s(b)}", flush=True)
    sub = B.subset_designs(1, n, n_control)
    sub = [j for _, j in sub]
    control_rms(hc, params, sub[:1], om_c, q_c, metrics, tau)  # import and first call
    t0 = time.perf_counter()
    c_vals = control_rms(hc, params, sub, om_c, q_c, metrics, tau)
    t_c = time.perf_counter() - t0
    print(f"  python-control: {B.fmt_s(t_c / len(sub))} per design ({len(sub)} designs)",
          flush=True)
    nb_c = rows["numba loop, parallel, converged rule"]["vals"]
    nb_s = rows["numba loop, parallel, suspopt's rule"]["vals"]
    checks = dict(
        control_vs_numba=B.max_rel(c_vals, nb_c[sub]),
        numba_vs_sweep_same_rule=B.max_rel(nb_s, s_vals),
        serial_vs_parallel=max(B.max_rel(rows["numba loop, serial, converged rule"]["vals"],
                                         nb_c), 0.0),
        sweep_vs_converged=B.max_rel(s_vals, nb_c),
        sweep_vs_converged_per_metric={c: B.max_rel(s_vals[:, j], nb_c[:, j])
                                       for j, c in enumerate(cols)},
        order_ok=order_ok)
    print("  checks: " + ", ".join(f"{k_} {v:.1e}" for k_, v in checks.items()
                                   if isinstance(v, float)), flush=True)
    return dict(label=label, n=n, metrics=cols, first=first, warm=best, warm_med=med,
                warm_k=k, nodes=g.size, panels=panels, conv=conv, rows=rows,
                compile=compile_s, control=dict(time=t_c / len(sub) * n, per=t_c / len(sub),
                                                measured=len(sub), nodes=om_c.size),
                checks=checks)


# --------------------------------------------------------------------------- report
def _table(r):
    n = r["n"]
    converged = {k: v for k, v in r["rows"].items() if "converged" in k}
    brute = min(v["time"] for v in converged.values())
    brute_name = min(converged, key=lambda k: converged[k]["time"])
    same = {k: v for k, v in r["rows"].items() if "suspopt's" in k}
    same_best = min(v["time"] for v in same.values())
    ck = r["checks"]
    lines = [f"**{r['label']}** — {n} designs, metrics {', '.join(r['metrics'])}; converged "
             f"rule: Gauss-Legendre {r['panels']}x16 equal ln-f panels = {r['panels'] * 16} "
             f"nodes (mean-square error against the dense {r['conv']['dense_nodes']}-node "
             "reference, sample of 64 designs: "
             + ", ".join(f"{p}x16 {e:.0e}" for p, e in r["conv"]["errs"].items())
             + f"); suspopt's rule (the sweep's default: `half_car_grid` graded at the "
             f"box's resonances) {r['nodes']} nodes.", "",
             "| method | rule (nodes) | time for all designs | per design | designs timed | "
             "vs compiled loop (converged) | max rel. diff. | notes |",
             "| --- | --- | ---: | ---: | ---: | ---: | ---: | --- |"]
    c = r["control"]
    lines.append(f"| (a) python-control per design | converged ({c['nodes']}) | "
                 f"{B.fmt_s(c['time'])} | {B.fmt_s(c['per'])} | {c['measured']} (scaled) | "
                 f"{c['time'] / brute:.3g} x | {ck['control_vs_numba']:.1e} vs (b) | "
                 f"scaled linearly from {c['measured']} designs |")
    for name, v in r["rows"].items():
        diff = (f"{ck['numba_vs_sweep_same_rule']:.1e} vs (c)" if "suspopt's" in name
                else "0 (reference)" if name == "numba loop, parallel, converged rule"
                else f"{ck['serial_vs_parallel']:.1e} vs parallel")
        lines.append(f"| (b) {name} | {name.split(', ')[-1].replace(' rule', '')} "
                     f"({v['nodes']}) | {B.fmt_s(v['time'])} | {B.fmt_s(v['time'] / n)} | {n} | "
                     f"{v['time'] / brute:.3g} x | {diff} | best of {v['repeats']}, median "
                     f"{B.fmt_s(v['median'])}; compile+first {B.fmt_s(r['compile'][name])} |")
    lines.append(f"| (c) suspopt so.sweep, warm | suspopt's ({r['nodes']}) | "
                 f"{B.fmt_s(r['warm'])} | {B.fmt_s(r['warm'] / n)} | {n} | "
                 f"{r['warm'] / brute:.3g} x | {ck['sweep_vs_converged']:.1e} vs (b) converged "
                 f"| best of {r['warm_k']}, median {B.fmt_s(r['warm_med'])}; DataFrame included |")
    lines.append(f"| (c) suspopt so.sweep, first call | suspopt's ({r['nodes']}) | "
                 f"{B.fmt_s(r['first'])} | | {n} | {r['first'] / brute:.3g} x | | compile "
                 f"{B.fmt_s(r['first'] - r['warm'])} (first call - warm) |")
    per = ", ".join(f"{k} {v:.0e}" for k, v in ck["sweep_vs_converged_per_metric"].items())
    lines += ["", f"Sweep against the brute force on the converged rule, per metric: {per}.", ""]
    targets = [
        (f"{r['label']}: warm sweep <= compiled loop ({brute_name})",
         f"{r['warm'] / brute:.2f} x ("
         + (f"{brute / r['warm']:.2g}x faster)" if r["warm"] <= brute
            else f"{r['warm'] / brute:.2g}x slower)"), r["warm"] <= brute),
        (f"{r['label']}: sweep values within {TOL_VALUES:g} of the converged brute force",
         f"{ck['sweep_vs_converged']:.1e}", ck["sweep_vs_converged"] <= TOL_VALUES),
        (f"{r['label']}: python-control = numba on the converged rule (<= {TOL_SAME:g})",
         f"{ck['control_vs_numba']:.1e}", ck["control_vs_numba"] <= TOL_SAME),
        (f"{r['label']}: numba = suspopt on suspopt's rule (<= {TOL_SAME:g})",
         f"{ck['numba_vs_sweep_same_rule']:.1e}", ck["numba_vs_sweep_same_rule"] <= TOL_SAME),
        (f"{r['label']}: (info) warm sweep vs compiled loop on suspopt's own rule",
         f"{r['warm'] / same_best:.2f} x", None),
    ]
    return lines, targets


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes (a check, not a benchmark)")
    ap.add_argument("--no-write", action="store_true", help="do not write RESULTS.md")
    ap.add_argument("--no-seat", action="store_true", help="only the car without a seat")
    ap.add_argument("--control-designs", type=int, default=50,
                    help="designs python-control is timed on (scaled to all; default 50)")
    args = ap.parse_args(argv)

    import suspopt as so
    from suspopt.models.half_car import Seat

    car = so.reference_car()
    hc = car.half_car()
    ref_k = (float(hc.front_spring_stiffness), float(hc.rear_spring_stiffness))
    if args.quick:
        axes = dict(front_spring_stiffness=np.array([0.5, 2.0]) * ref_k[0],
                    front_damping=np.array([1000.0, 4000.0, 9000.0]),
                    rear_spring_stiffness=np.array([0.5, 2.0]) * ref_k[1],
                    rear_damping=np.array([1000.0, 4000.0, 9000.0]))
        n_control, min_total = 3, 0.05
    else:
        axes = dict(front_spring_stiffness=SPRING_FACTORS * ref_k[0], front_damping=DAMPING,
                    rear_spring_stiffness=SPRING_FACTORS * ref_k[1], rear_damping=DAMPING)
        n_control, min_total = args.control_designs, 2.0
    variants = [("no seat (`reference_car().half_car()`)", hc, None)]
    if not args.no_seat:
        variants.append(("with a seat", car.half_car(seat=Seat(**SEAT)), SEAT_WEIGHTING))
    results = [run_variant(so, h, label, axes, w, n_control, min_total)
               for label, h, w in variants]

    lines = ["**QUICK CHECK (`--quick`): reduced sizes, not a benchmark.**\n"] if args.quick \
        else []
    lines += [
        "Half car of the reference vehicle (dynamic index 1; `half_car()` of the reference "
        "vehicle has no seat, so the seat row adds a typical compliant seat: "
        f"{SEAT['mass']:g} kg, 4 Hz, damping ratio 0.25, {SEAT['position']:g} m ahead of the "
        f"centre of gravity, {SEAT['height']:g} m high), front spring x front damper x rear "
        f"spring x rear damper = {' x '.join(str(v.size) for v in axes.values())}, springs "
        f"{', '.join(f'{x:g}' for x in SPRING_FACTORS)} x the reference's, dampers "
        "1000-9000 Ns/m; road severity 1e-05, waviness 2.5, 80 km/h (delay L/v = "
        f"{float(hc.wheelbase) / SPEED * 1e3:.1f} ms), 0.1-50 Hz. (a) python-control "
        "`frequency_response` of `half_car_state_space` per design (rear input column x "
        "e^(-j omega L/v) added to the front's), timed on a subset and scaled per design; "
        "(b) a hand-written numba loop (equations of motion written in the script, one "
        "complex linear solve per node and design, delayed rear forcing), timed after "
        "compilation; (c) `so.sweep` on its default rule, DataFrame included. The converged "
        "rule is the coarsest equal-ln-f Gauss-Legendre rule that, with every finer one "
        f"tried, is within {CONVERGED:g} of a dense reference (panels <= 0.01 in ln f and "
        "<= 0.5 rad of delay phase). Warm = best of several calls after a first "
        "(compiling) call; the machine was shared, so timings are noisy.", ""]
    targets = []
    for r in results:
        t_lines, t = _table(r)
        lines += t_lines
        targets += t
    lines += ["| target | measured | verdict |", "| --- | ---: | --- |"]
    lines += [f"| {t} | {m} | {'—' if ok is None else B.verdict(ok)} |" for t, m, ok in targets]
    body = "\n".join(lines)
    print(body)
    if not args.no_write:
        write_section(NAME, "Half-car sweep: 2916 designs, python-control vs numba vs suspopt",
                      body)
    # exit 1 when a value check fails (the timing target is reported, not enforced)
    values_ok = all(ok for t, _, ok in targets if ok is not None and "warm sweep" not in t)
    return 0 if values_ok and all(r["checks"]["order_ok"] for r in results) else 1

if __name__ == "__main__":
    sys.exit(main())
