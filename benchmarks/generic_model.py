"""The generic path of a LinearModel against the quarter car's closed-form fast path.

Issue 17's target: a model without a fast path (the seated quarter car of the contract)
within 3x of the quarter car's fast path per design and node.  In one run, on one batch
size, for the same output (tyre force), road and speed:

* the entry points, ``so.mean_square(model, road, v, output, grid=...)``, each with
  its default rule (the quarter car: FrequencyGrid.default(); the seated quarter car:
  the engine's default rule from its exact poles) and on one fixed rule (256
  Gauss-Legendre nodes, 0.1-50 Hz), everything included (validation, the exact-pole
  checks, the resolution of flagged designs);
* the kernels on the fixed rule: the quarter car's moment form
  (:func:`suspopt.spectra.kernel.mean_squares`) against
  :func:`suspopt.spectra.modal.column_mean_squares` without and with the exact poles
  (the transfer polynomials for n <= MAX_COORDINATES: computed by the kernel, or taken
  from the exact poles' call as so.mean_square does), and the residue form (one
  eigen-decomposition per design: the path of models above MAX_COORDINATES) for
  reference.

Timings are warm (compiled before timing), each the median of five minima over repeated
rounds that interleave the paths (the machine is shared: the minimum is the least disturbed
run, and the median of several keeps one lucky or unlucky run out of the ratio);
"per design and node" divides by designs x the rule's nodes.  The values are checked:
the seated quarter car's mean squares on the fixed rule against the residue form.

    python benchmarks/generic_model.py [--designs 1000] [--rounds 15] [--repeats 5] [--quick]
        [--no-write]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import suspopt as so
from suspopt.models.linear import Field, LinearModel, Output, SecondOrder, Wheel
from suspopt.spectra import engine, kernel, modal

sys.path.insert(0, str(Path(__file__).parent))
from _results import write_section  # noqa: E402


def seated_quarter_car(p):
    """Issue 17's user model: q = (z_u, z_s, z_c)."""
    ms, mu, mc = p["sprung_mass"], p["unsprung_mass"], p["seat_mass"]
    k, c, kt = p["spring_stiffness"], p["damping"], p["tyre_stiffness"]
    kc, cc = p["seat_stiffness"], p["seat_damping"]
    z = 0.0 * ms
    return SecondOrder(
        mass=jnp.diag(jnp.stack([mu, ms, mc])),
        damping=jnp.array([[c, -c, z], [-c, c + cc, -cc], [z, -cc, cc]]),
        stiffness=jnp.array([[k + kt, -k, z], [-k, k + kc, -kc], [z, -kc, kc]]),
        road_stiffness=jnp.array([[kt], [z], [z]]), road_damping=jnp.zeros((3, 1)),
        outputs={"seat_accel_z": Output("m/s^2", acceleration=[0.0, 0.0, 1.0]),
                 "body_accel": Output("m/s^2", acceleration=[0.0, 1.0, 0.0]),
                 "travel": Output("m", displacement=[1.0, -1.0, 0.0]),
                 "tyre_force": Output("N", displacement=jnp.array([-kt, z, z]),
                                      road_displacement=jnp.array([kt]))})


FIELDS = {"sprung_mass": Field(400.0, "kg"), "unsprung_mass": Field(45.0, "kg"),
          "spring_stiffness": Field(20000.0, "N/m"),
          "damping": Field(1500.0, "N s/m", bounds=(0.0, 1e5)),
          "tyre_stiffness": Field(230000.0, "N/m"), "seat_mass": Field(80.0, "kg"),
          "seat_stiffness": Field(60000.0, "N/m"),
          "seat_damping": Field(1200.0, "N s/m", bounds=(0.0, 1e5))}


@jax.jit
def _residue_form(model, omega, q, output):
    """The mean square of one output in residue form (eig per design, 2n poles per node)."""
    u = modal._modal_sums(modal.modal_form(model.matrices()), omega, (output,))
    return jnp.sum((u[0][..., 0, 0, :] ** 2 + u[1][..., 0, 0, :] ** 2) * q, axis=-1)


def _timed(fn):
    t0 = time.perf_counter()
    jax.block_until_ready(fn())
    return time.perf_counter() - t0


def measure(cases: dict, rounds: int, repeats: int = 1) -> dict:
    """Warm time [s] of each case: the median over ``repeats`` of the minimum over
    ``rounds`` rounds interleaving the cases (the machine is shared: a minimum alone moved
    the ratio by 30 % from run to run)."""
    for fn in cases.values():
        jax.block_until_ready(fn())
    runs = []
    for _ in range(repeats):
        best = {k: np.inf for k in cases}
        for _ in range(rounds):
            for k, fn in cases.items():
                best[k] = min(best[k], _timed(fn))
        runs.append(best)
    return {k: float(np.median([r[k] for r in runs])) for k in cases}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--repeats", type=int, default=5, help="the median of this many minima")
    ap.add_argument("--quick", action="store_true", help="64 designs, 2 rounds, no write")
    ap.add_argument("--no-write", action="store_true", help="do not write RESULTS.md")
    args = ap.parse_args(argv)
    if args.quick:
        args.designs, args.rounds, args.repeats = 64, 2, 1
    n, out = args.designs, "tyre_force"
    damping = np.linspace(800.0, 8000.0, n)
    qc = so.reference_car().corner("front").replace(damping=damping)
    seated = LinearModel(seated_quarter_car, FIELDS, [Wheel(0.0)],
                         exposure={"z": ("seat_accel_z", "Wk", 1.0)},
                         name="seated quarter car").replace(damping=damping)
    road, v = so.PowerLawRoad(severity=10e-6, waviness=2.5), 22.0
    fixed = so.FrequencyGrid.default()
    rule_seated = engine.default_rule(seated, v)
    o = seated.output_names.index(out)
    with jax.enable_x64(True):
        om, w = jnp.asarray(fixed.omega), jnp.asarray(fixed.weights)
        q = road.psd(om, v) * w
        tau = jnp.zeros((1, 1))
        tf = modal.exact_poles(seated, transfer_polynomials=True)[2]
        cases = {
            "qc default": lambda: so.mean_square(qc, road, v, out),
            "seated default": lambda: so.mean_square(seated, road, v, out),
            "qc fixed": lambda: so.mean_square(qc, road, v, out, grid=fixed),
            "seated fixed": lambda: so.mean_square(seated, road, v, out, grid=fixed),
            "qc kernel": lambda: kernel.mean_squares(qc, road, v, om, w, (out,), None),
            "seated kernel": lambda: modal.column_mean_squares(
                seated, tau, om, q[None, None], 1.0, (out,), False, False)[0],
            "seated kernel on tf": lambda: modal.column_mean_squares(
                seated, tau, om, q[None, None], 1.0, (out,), False, False, tf)[0],
            "seated kernel + poles": lambda: modal.column_mean_squares(
                seated, tau, om, q[None, None], 1.0, (out,), False, True),
            "residue form": lambda: _residue_form(seated, om, q, o),
        }
        t = measure(cases, args.rounds, args.repeats)
        got = np.asarray(cases["seated kernel"]())[..., 0, 0]
        ref = np.asarray(cases["residue form"]())
        agree = float(np.max(np.abs(got / ref - 1.0)))
    nodes = {"qc default": so.FrequencyGrid.default().size, "seated default": rule_seated.size}
    per = {k: 1e9 * t[k] / (n * nodes.get(k, fixed.size)) for k in t}
    rows = [
        ("entry point, default rule", "qc default", "seated default"),
        ("entry point, fixed rule (256 nodes)", "qc fixed", "seated fixed"),
        ("kernel, fixed rule", "qc kernel", "seated kernel"),
        ("kernel on the exact poles' transfer polynomials, fixed rule", "qc kernel",
         "seated kernel on tf"),
        ("kernel + exact poles, fixed rule", "qc kernel", "seated kernel + poles"),
        ("residue form (eig per design; n > MAX_COORDINATES), fixed rule", "qc kernel",
         "residue form"),
    ]
    body = ["| comparison | QuarterCar | per design-node | seated quarter car | per design-node "
            "| ratio |", "| --- | ---: | ---: | ---: | ---: | ---: |"]
    for label, a, b in rows:
        body.append(f"| {label} | {t[a] * 1e3:.2f} ms | {per[a]:.2f} ns | {t[b] * 1e3:.2f} ms "
                    f"| {per[b]:.2f} ns | **{per[b] / per[a]:.2f}x** |")
    body.append("")
    body.append(f"{n} designs (damping {damping[0]:g}-{damping[-1]:g} N s/m), tyre force, "
                f"{v * 3.6:g} km/h, w = 2.5; default rules: QuarterCar {nodes['qc default']} "
                f"nodes, seated quarter car {rule_seated.size} nodes ('{rule_seated.name}'); "
                f"median of {args.repeats} minima of {args.rounds} interleaved warm rounds. "
                f"Ratio = seated / QuarterCar per design and node (issue 17's target: <= 3x). "
                f"The seated quarter car's kernel (transfer polynomials) agrees with the "
                f"residue form "
                f"to {agree:.1e} relative.")
    text = "\n".join(body)
    print(text)
    if not (args.quick or args.no_write):
        write_section("generic_model", "Generic LinearModel path vs the quarter car's fast path",
                      text)


if __name__ == "__main__":
    main()
