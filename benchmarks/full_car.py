"""The full car's sweep (issue 18): 1296 designs through the modal path vs a numba solve loop.

3 x 3 x 3 x 3 x 4 x 4 = 1296 designs (front/rear spring, front/rear damper, front/rear
anti-roll bar) of the reference car's full car with a seat, at 80 km/h on a power-law road
with isotropic coherence, every output's mean square on one rule (the half car's rule for
the wheelbase delay, so.half_car_grid; a finer rule's change is printed as the rule's
error).  The reference is a compiled numba loop of per-frequency linear solves of the same
M, C, K (the model's matrices; their assembly is checked against an independent one in
tests/test_full_car.py) with the 4 x 4 wheel cross-spectral matrix; values must agree to
1e-6 and the warm so.sweep should be no slower (its rows are also checked against the
numba solve on a converged rule for 24 designs spread over the grid).  python-control's
per-design frequency response gives the scale of a per-design tool.

    python benchmarks/full_car.py [--quick] [--accuracy]

``--accuracy``: the rule's error for every output over speeds 1-40 m/s and power-law
roads 2 <= w <= 3 against a converged reference (Gauss-Legendre on 1200 and 2400 log
panels, whose own difference is printed), in its own section.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import jax
import numpy as np

import suspopt as so
from suspopt.models.full_car import FULL_CAR_OUTPUTS
from suspopt.spectra import modal

sys.path.insert(0, str(Path(__file__).parent))
from _results import write_section  # noqa: E402

SPEED = 80 / 3.6
SEAT = so.Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6,
               lateral_position=0.35)
AXES = {"front_spring_stiffness": np.array([20e3, 30.8e3, 45e3]),
        "rear_spring_stiffness": np.array([20e3, 29.9e3, 45e3]),
        "front_damping": np.array([2e3, 4.5e3, 7e3]),
        "rear_damping": np.array([2e3, 3.5e3, 6e3]),
        "front_anti_roll_stiffness": np.array([0.0, 1e4, 3e4, 6e4]),
        "rear_anti_roll_stiffness": np.array([0.0, 5e3, 1.5e4, 3e4])}


def designs():
    """The 1296-design FullCar (fields broadcast over six axes)."""
    car = so.reference_car().full_car(roll_inertia=550.0, front_track=1.55, rear_track=1.53,
                                      seat=SEAT)
    nd = len(AXES)
    shaped = {k: v.reshape((1,) * i + (-1,) + (1,) * (nd - 1 - i))
              for i, (k, v) in enumerate(AXES.items())}
    return car.replace(**shaped)


def best(fn, repeats=3):
    jax.block_until_ready(fn())
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - t0)
    return min(times)


def numba_reference(fc, omega, weights, psd, gamma):
    """Mean squares (designs, outputs) by numba: one complex solve per design and node."""
    import numba

    mats = fc.matrices()                          # the engine's M C K of each design
    flat = {k: np.asarray(getattr(mats, k)).reshape((-1,) + getattr(mats, k).shape[-2:])
            for k in ("mass", "damping", "stiffness", "road_stiffness", "road_damping",
                      "c_d", "c_v", "c_a", "d_d", "d_v")}
    x = np.array([w.position for w in fc.wheels])
    tau = (x.max() - x) / SPEED
    left = np.array([w.track == "left" for w in fc.wheels])

    @numba.njit(cache=False, fastmath=False)
    def kernel(m, c, k, kr, cr, cd, cv, ca, dd, dv, omega, weights, psd, gamma, tau, left):
        designs, outs, wheels = m.shape[0], cd.shape[1], kr.shape[2]
        res = np.zeros((designs, outs))
        for d in range(designs):
            for i in range(omega.size):
                s = 1j * omega[i]
                z = m[d] * s * s + c[d] * s + k[d] + 0j
                q = np.linalg.solve(z, kr[d] + s * cr[d] + 0j)      # (n, W)
                h = (cd[d] + s * cv[d] + s * s * ca[d]) @ q + dd[d] + s * dv[d]
                e = np.exp(-s * tau)
                for o in range(outs):
                    acc = 0.0
                    for a in range(wheels):
                        for b in range(wheels):
                            cab = 1.0 if left[a] == left[b] else gamma[i]
                            acc += cab * (h[o, a] * e[a] * np.conj(h[o, b] * e[b])).real
                    res[d, o] += weights[i] * psd[i] * acc
        return res

    args = [flat[k] for k in ("mass", "damping", "stiffness", "road_stiffness", "road_damping",
                              "c_d", "c_v", "c_a", "d_d", "d_v")]
    args += [omega, weights, psd, gamma, tau, left]
    kernel(*(a[:1] if i < 10 else a for i, a in enumerate(args)))      # compile
    t0 = time.perf_counter()
    out = kernel(*args)
    return out, time.perf_counter() - t0


RULE_NAME = ["so.half_car_grid (the half car's rule sized for the wheelbase delay)"]


def rule_for(fc, speed):
    """The rule a full car gets: the engine's default when merged, else the half car's."""
    try:
        from suspopt.spectra.engine import default_rule
    except ImportError:
        return so.half_car_grid(speed, float(fc.wheelbase))
    RULE_NAME[0] = "suspopt.spectra.engine.default_rule (the engine's default)"
    return default_rule(fc, speed)


def accuracy():
    """Largest relative error of the rule over outputs, per (waviness, speed)."""
    fc = designs().replace(**{k: v[1] for k, v in AXES.items()})
    refs = [so.FrequencyGrid.gauss_log(0.1, 50.0, panels=p) for p in (1200, 2400)]
    body = ["| waviness | speed [m/s] | rule nodes | max relative error (14 outputs) | "
            "reference's own |", "| ---: | ---: | ---: | ---: | ---: |"]
    worst = 0.0
    for w in (2.0, 2.5, 3.0):
        road = so.PowerLawRoad(severity=10e-6, waviness=w)
        for v in (1.0, 2.0, 5.0, 10.0, 20.0, 40.0):
            g = rule_for(fc, v)
            got, r1, r2 = (modal.mean_squares(fc, road, v, x.omega, x.weights)
                           for x in (g, *refs))
            err = max(abs(float(got[k]) / float(r2[k]) - 1) for k in got)
            own = max(abs(float(r1[k]) / float(r2[k]) - 1) for k in got)
            worst = max(worst, err)
            body.append(f"| {w:g} | {v:g} | {g.size} | {err:.1e} | {own:.1e} |")
    body += ["", f"The reference car's full car with a seat (0.35 m off the centreline), bars "
                 f"1e4/5e3 N m/rad, isotropic coherence, 0.1-50 Hz, rule {RULE_NAME[0]}; worst "
                 f"**{worst:.1e}** (issue 18: <= 1e-6)."]
    text = "\n".join(body)
    print(text)
    write_section("full_car_accuracy", "Full car: accuracy of its rule", text)


def sweep_call(base, road, grid):
    """so.sweep of the 1296 designs (six axes, all 14 outputs) on ``grid``: a DataFrame."""
    return so.sweep(base, road=road, speed=SPEED, output=tuple(FULL_CAR_OUTPUTS), grid=grid,
                    progress=False, **AXES)


def sweep_rule(base, road):
    """The rule so.sweep takes by default for the six axes (grid=None)."""
    from suspopt.sweeps.linear import linear_sweep_plan

    return linear_sweep_plan(base, road, SPEED, tuple(FULL_CAR_OUTPUTS), **AXES).grid


def converged_check(fc, df, road, names, picks):
    """Largest relative difference of the sweep's rows ``picks`` from the numba solve on a
    converged rule (Gauss-Legendre on 600 x 12 log-panel nodes over the same band)."""
    ref_grid = so.FrequencyGrid.gauss_log(0.1, 50.0, panels=600)
    om, w = np.asarray(ref_grid.omega), np.asarray(ref_grid.weights)
    sample = fc.replace(**{k: np.reshape(np.broadcast_to(v, fc.shape), -1)[picks]
                           for k, v in fc.values.items()})
    gamma = np.reshape(modal.track_coherence(sample, road, SPEED, om), (-1, om.size))[0].copy()
    # (one separation: the axes leave the tracks as they are)
    ref, _t = numba_reference(sample, om, w, np.asarray(road.psd(om, SPEED)), gamma)
    got = np.stack([df[f"{k}_rms"].to_numpy()[picks] ** 2 for k in names], axis=1)
    return float(np.max(np.abs(got - ref) / np.abs(ref))), ref_grid.size


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="no python-control row, no write")
    ap.add_argument("--accuracy", action="store_true", help="the rule's accuracy only")
    ap.add_argument("--no-write", action="store_true", help="do not write RESULTS.md")
    args = ap.parse_args(argv)
    jax.config.update("jax_enable_x64", True)   # a script: the internals it calls in float64
    if args.accuracy:
        return accuracy()
    load = os.getloadavg()[0]
    fc = designs()
    base = fc.replace(**{k: v[0] for k, v in AXES.items()})
    road = so.PowerLawRoad(severity=10e-6, waviness=2.5)
    grid = sweep_rule(base, road)
    om, w = np.asarray(grid.omega), np.asarray(grid.weights)
    gamma = modal.track_coherence(fc, road, SPEED, om)
    names = tuple(FULL_CAR_OUTPUTS)
    t_cold = time.perf_counter()
    df = sweep_call(base, road, None)
    t_cold = time.perf_counter() - t_cold
    t_sweep = best(lambda: sweep_call(base, road, None))
    t_modal = best(lambda: modal.mean_squares(fc, road, SPEED, om, w, coherence=gamma))
    psd = np.asarray(road.psd(om, SPEED))
    ref, t_numba = numba_reference(fc, om, w, psd, np.broadcast_to(gamma, om.shape).copy())
    ms = np.stack([df[f"{k}_rms"].to_numpy() ** 2 for k in names], axis=1)
    err = float(np.max(np.abs(ms - ref) / np.abs(ref)))
    picks = np.unique(np.linspace(0, ms.shape[0] - 1, 24).astype(int))
    err_conv, conv_nodes = converged_check(fc, df, road, names, picks)
    rows = [("so.sweep (6 axes, 14 outputs, its default rule), warm", t_sweep),
            ("so.sweep, first call (compile included)", t_cold),
            ("modal.mean_squares (residue form, the batch at once), warm", t_modal),
            ("numba loop of per-frequency 8x8 solves, same rule", t_numba)]
    if not args.quick:
        import control

        one = fc.replace(**{k: v[0] for k, v in AXES.items()})
        a, b, c, d = modal.state_space(one, ("seat_accel_y",))
        sys_ = control.ss(a, b, c, d)
        t0 = time.perf_counter()
        for _ in range(5):
            sys_(1j * om)
        rows.append(("python-control frequency response, 1 output x 1296 designs (from 5)",
                     (time.perf_counter() - t0) / 5 * 1296))
    body = ["| path | time | per design and node |", "| --- | ---: | ---: |"]
    per = 1e9 / (1296 * om.size)
    body += [f"| {n} | {t * 1e3:.1f} ms | {t * per:.0f} ns |" for n, t in rows]
    body.append("")
    body.append(f"1296 designs x {om.size} nodes ({grid.name}), all {len(names)} outputs, "
                f"80 km/h, w = 2.5, isotropic coherence (B = 1.54 m), seat 0.35 m left of "
                f"the centreline; max relative difference of the mean squares, sweep vs "
                f"numba on the same rule **{err:.2e}**, sweep vs numba on a converged rule "
                f"({conv_nodes} nodes, {picks.size} designs spread over the grid) "
                f"**{err_conv:.2e}** (issue 18: <= 1e-6); sweep / numba = "
                f"**{t_sweep / t_numba:.2f}x** (target <= 1; one thread of numba, XLA's own "
                f"threads; load average {load:.1f} at the start).")
    text = "\n".join(body)
    print(text)
    if not (args.quick or args.no_write):
        write_section("full_car", "Full car: 1296-design sweep vs a numba solve loop", text)


if __name__ == "__main__":
    main()
