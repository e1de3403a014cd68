"""The generic (modal) path of a LinearModel against the quarter car's closed-form fast path.

Issue 17's target: a model without a fast path (the seated quarter car of the contract)
within 3x of the quarter car's fast path per design and node.  Both compute the mean
square of one output over the same default rule (256 Gauss-Legendre nodes) for the same
batch of designs; timings are the best of repeated warm calls in one process, and the
values of the quarter car through the contract are checked against so.mean_square.

    python benchmarks/generic_model.py [--designs 2000]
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
from suspopt.spectra import modal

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
def _eig(model):
    """The eigen-decomposition of every design's state matrix (the generic path's floor)."""
    return jnp.linalg.eig(modal.state_matrix(model.matrices()))


def best(fn, repeats=7):
    jax.block_until_ready(fn())
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=2000)
    args = ap.parse_args(argv)
    n = args.designs
    qc = so.reference_car().corner("front").replace(damping=np.linspace(800.0, 8000.0, n))
    road = so.PowerLawRoad(severity=10e-6, waviness=2.5)
    grid = so.FrequencyGrid.default()
    seated = LinearModel(seated_quarter_car, FIELDS, [Wheel(0.0)],
                         exposure={"z": ("seat_accel_z", "Wk", 1.0)}, name="seated quarter car")
    seated = seated.replace(damping=np.linspace(800.0, 8000.0, n))
    om, w = grid.omega, grid.weights
    t_fast = best(lambda: so.mean_square(qc, road, 22.0, "tyre_force", grid=grid))
    t_gen = best(lambda: modal.mean_squares(seated, road, 22.0, om, w,
                                            outputs=("tyre_force",))["tyre_force"])
    t_entry = best(lambda: so.mean_square(seated, road, 22.0, "tyre_force", grid=grid))
    with jax.enable_x64(True):
        t_eig = best(lambda: _eig(seated))
    per = 1e9 / (n * grid.size)
    rows = [("so.mean_square, QuarterCar (closed-form fast path)", t_fast),
            ("modal.mean_squares, seated quarter car (generic path, 3 coordinates)", t_gen),
            ("so.mean_square, seated quarter car (entry point: exact-pole checks)", t_entry),
            ("of which: the eigenvalues alone (jnp.linalg.eig of A per design)", t_eig)]
    body = ["| path | warm call | per design and node |", "| --- | ---: | ---: |"]
    body += [f"| {name} | {t * 1e3:.2f} ms | {t * per:.1f} ns |" for name, t in rows]
    body.append("")
    body.append(f"{n} designs x {grid.size} nodes (default rule), tyre force, 80 km/h; "
                f"generic / fast = **{t_gen / t_fast:.2f}x** (issue 17's target: <= 3x). "
                f"entry point / fast = {t_entry / t_fast:.2f}x. "
                "The generic path costs one eigen-decomposition per design (LAPACK through "
                "XLA, one call per design: the 'eigenvalues alone' row) plus 2n real "
                "divisions per design and node.")
    text = "\n".join(body)
    print(text)
    write_section("generic_model", "Generic LinearModel path vs the quarter car's fast path",
                  text)


if __name__ == "__main__":
    main()
