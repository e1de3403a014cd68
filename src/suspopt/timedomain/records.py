"""Sampled road records (what every simulation shares).

:func:`check_track` validates a sampled road and :func:`simulation_bytes` sizes a
simulation before it is allocated.  A model's module gives :func:`suspopt.simulate` its
own exact simulation with :func:`suspopt.models.linear.register_simulation` (the quarter
car's and the half car's with its wheelbase delay); any other LinearModel's is
:mod:`suspopt.timedomain.linear`.
"""

from __future__ import annotations

import numpy as np

from ..errors import SuspoptError

__all__ = ["MAX_ROAD_HEIGHT", "check_track", "simulation_bytes"]

#: Largest road height |z| [m] a sampled track may have (above it the squares of the
#: responses overflow float64 long before any road is that high: Everest is 8849 m).
MAX_ROAD_HEIGHT = 1.0e4

def simulation_bytes(n_designs: int, n_samples: int, n_states: int, n_outputs: int) -> float:
    """Estimated peak memory of a simulation [bytes], sized before anything is allocated.

    8 bytes a value, per design and sample: the states three times (the scan's
    output, its concatenation with the start, the host copy), each output four
    times (its value, two temporaries of its formula, the frame's copy), and the
    ``design`` and ``time`` columns with their repeats (4); per sample, the
    track and its inputs (16).  Checked against tracemalloc (host) plus XLA's
    buffer assignment of the scan (``compiled.memory_analysis()``) in
    tests/test_sweep_budget.py.
    """
    return 8.0 * (float(n_designs) * n_samples * (3 * n_states + 4 * n_outputs + 4)
                  + 16.0 * n_samples)


def check_track(x, z):
    """Validated float64 copies of a sampled road and its step.

    Parameters
    ----------
    x, z : array_like (N,)
        Distance along the road [m] (uniformly spaced, increasing, N >= 3) and
        road height [m], finite, |z| <= MAX_ROAD_HEIGHT.

    Returns
    -------
    x, z : ndarray (N,)
    dx : float
        The mean step (x[-1] - x[0]) / (N - 1) [m].

    Raises
    ------
    SuspoptError
        Naming the first bad sample or step.
    """
    try:
        x = np.asarray(x, dtype=np.float64)
        z = np.asarray(z, dtype=np.float64)
    except (TypeError, ValueError):
        raise SuspoptError("x and z must be arrays of numbers [m]") from None
    if x.ndim != 1 or z.ndim != 1 or x.shape != z.shape:
        raise SuspoptError(f"x and z must be 1-D of one length, got shapes {x.shape} and "
                           f"{z.shape}")
    if x.size < 3:
        raise SuspoptError(f"x has {x.size} samples; at least 3 are required")
    for name, arr in (("x", x), ("z", z)):
        bad = ~np.isfinite(arr)
        if bad.any():
            i = int(np.argmax(bad))
            raise SuspoptError(f"{name}[{i}] = {float(arr[i])!r} is not finite; finite values "
                               "[m] are required")
    high = np.abs(z) > MAX_ROAD_HEIGHT
    if high.any():
        i = int(np.argmax(high))
        raise SuspoptError(f"z[{i}] = {float(z[i]):.6g} m is not a road height; |z| <= "
                           f"{MAX_ROAD_HEIGHT:g} m is allowed (a profile relative to any datum "
                           "on Earth)")
    step = np.diff(x)
    dx = float(x[-1] - x[0]) / (x.size - 1)
    if not dx > 0:
        raise SuspoptError("x must increase (distance along the road [m])")
    off = np.abs(step - dx) > 1e-6 * dx
    if off.any():
        i = int(np.argmax(off))
        raise SuspoptError(f"x is not uniformly spaced: step {i} (x[{i + 1}] - x[{i}] = "
                           f"{float(step[i])!r} m) differs from the mean step {dx!r} m by more "
                           "than 1e-6 relative")
    return x, z, dx
