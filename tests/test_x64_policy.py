"""Issue 9 defect 4: suspopt computes in float64 but never changes the user's JAX settings.

Each check runs in a fresh interpreter (the global flag is process state): once with
the user's default (x64 off) and once with x64 switched on globally; the flag must be
as the user left it afterwards, and every result float64 and identical to the last digit.
"""

import json
import os
import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent("""
    import json, sys
    import jax
    import numpy as np
    before = bool(jax.config.jax_enable_x64)
    import suspopt as so
    car = so.reference_car(); qc = car.corner("front"); route = so.reference_route()
    road = so.PowerLawRoad(10e-6, 2.5)
    out = {}
    r = so.rms(qc.replace(damping=np.array([1500.0, 3000.0])), road, 22.0,
               output=("sprung_accel", "tyre_force"), weighting=None)
    out["rms"] = [np.asarray(v).tolist() for v in r.values()]
    out["rms_dtype"] = str(np.asarray(r["sprung_accel"]).dtype)
    df = so.sweep(qc, road=road, speed=[20.0, 25.0], damping=[1000.0, 2000.0], progress=False)
    out["sweep"] = df["sprung_accel_rms"].tolist()
    out["sweep_dtype"] = str(df["sprung_accel_rms"].dtype)
    out["fr"] = np.abs(so.frequency_response(qc, np.array([1.0, 10.0]), "tyre_force")).tolist()
    plan = so.optimise_speeds(qc, route, exposure_limit=1.15)
    out["plan"] = [plan.trips_per_day, plan.exposure]
    out["damping"] = float(so.optimal_damping(qc, road, 22.0).damping)
    front = so.pareto_front(qc, road, 22.0, n_points=5)
    out["front"] = front.points["damping"].tolist()
    x, z = so.road_profile(road, length=50.0, dx=0.05, seed=1)
    sim = so.simulate(qc, x, z, speed=20.0)
    out["sim"] = float(np.sqrt(np.mean(sim["sprung_accel"].to_numpy() ** 2)))
    out["psd"] = np.asarray(road.psd(np.array([1.0, 2.0]), 20.0)).tolist()
    out["flag_before"] = before
    out["flag_after"] = bool(jax.config.jax_enable_x64)
    out["user_dtype_after"] = str(jax.numpy.asarray(1.0).dtype)
    print(json.dumps(out))
""")


def _start(x64: bool) -> subprocess.Popen:
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("JAX_ENABLE_X64", None)
    if x64:
        env["JAX_ENABLE_X64"] = "1"
    return subprocess.Popen([sys.executable, "-c", SCRIPT], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _result(proc: subprocess.Popen) -> dict:
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err[-3000:]
    return json.loads(out.strip().splitlines()[-1])


def test_global_flag_untouched_and_results_float64_to_the_last_digit():
    # one after the other: the second process finds the first one's kernels in the run's
    # compilation cache (conftest; a kernel traced differently under the global flag has
    # another cache key and is compiled anew), ~half the CPU of two cold processes
    off = _result(_start(False))
    on = _result(_start(True))
    assert off["flag_before"] is False and off["flag_after"] is False
    assert off["user_dtype_after"] == "float32"  # the user's own JAX is still float32
    assert on["flag_before"] is True and on["flag_after"] is True
    assert off["rms_dtype"] == off["sweep_dtype"] == "float64"
    for key in ("rms", "sweep", "fr", "plan", "damping", "front", "sim", "psd"):
        assert off[key] == on[key], key
