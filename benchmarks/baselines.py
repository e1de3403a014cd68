"""Baseline implementations that the benchmarks time suspopt against.

Nothing here calls suspopt's numerical code: every baseline is written from
the equations (or the report's MATLAB) with numpy, scipy, python-control or
numba, so that agreement with suspopt is a real check.  numba and
python-control are benchmark/test-only dependencies; the package never
imports them.

Model (the report's Eqs. 1-5, 12, 19-22; closed form as in
``suspopt/quarter_car.py``), with P = c_s + d_s s, T = c_t + d_t s::

    Delta(s)      = m_s m_u s^4 + ((m_s + m_u) P + m_s T) s^2 + T P
    sprung_accel  = s^2 T P / Delta
    tyre_force    = s^2 T (m_s m_u s^2 + (m_s + m_u) P) / Delta
    travel        = m_s s^2 T / Delta

Road (the report's Listing 2, l. 23; compendium Eq. 5.29):
G(omega; v) = v^(w-1) Phi omega^(-w).  Mean square: sum_i G_y(omega_i) w_i.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

_HERE = Path(__file__).resolve().parent

# ---------------------------------------------------------------- reference data
#: The report's Task 2.2 stiffness factors and damping values (reference-data.md).
TASK22_STIFFNESS_FACTORS = np.array([0.5, 0.75, 1.0, 1.25, 1.5, 2.0])
TASK22_DAMPING = np.arange(1000.0, 9000.0 + 1e-9, 100.0)  # 81 values [Ns/m]
#: Task 2 road and speed.
TASK2_SEVERITY, TASK2_WAVINESS, TASK2_SPEED = 10e-6, 2.5, 80.0 / 3.6
#: The three reference roads of Task 3: name -> (severity, waviness).
REFERENCE_ROADS = {"smooth": (1e-6, 3.0), "rough": (10e-6, 2.5), "very_rough": (100e-6, 2.0)}


def front_corner():
    """The reference car's front corner as a dict of floats [SI] (via suspopt's data)."""
    import suspopt as so

    qc = so.reference_car().corner("front")
    return {n: float(getattr(qc, n)) for n in qc.field_names()}


def report_rule(f_min=0.1, f_max=50.0, df=0.01):
    """The report's frequency axis: (omega [rad/s], d_omega [rad/s]), 4991 nodes."""
    n = int(np.floor((f_max - f_min) / df + 1e-9)) + 1
    f = f_min + df * np.arange(n)
    return 2 * np.pi * f, 2 * np.pi * df


def road_psd(omega, severity, waviness, speed):
    """G(omega; v) = v^(w-1) Phi omega^(-w) [m^2/(rad/s)]."""
    return speed ** (waviness - 1.0) * severity * omega ** (-waviness)


# ------------------------------------------------------------------ timing tools
def best_time(fn, min_total=0.5, max_repeats=50, min_repeats=3):
    """Run ``fn`` repeatedly; return (best, median, n) wall-clock seconds per call.

    The best (minimum) of several calls is the least disturbed by other
    processes on a shared machine; the median is given as well.
    """
    times = []
    start = time.perf_counter()
    while (len(times) < min_repeats or time.perf_counter() - start < min_total) \
            and len(times) < max_repeats:
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times), len(times)


def run_python(code: str, timeout: float = 1800) -> tuple[str, int]:
    """Run ``code`` in a fresh Python; return (stdout, peak RSS of the child [bytes]).

    Peak RSS is read inside the child from /proc/self/status (VmHWM) and
    printed on the last line as ``PEAK_RSS <bytes>``; the child prints any
    other results before it.
    """
    tail = ("\nimport re as _re\n"
            "_s = open('/proc/self/status').read()\n"
            "print('PEAK_RSS', int(_re.search(r'VmHWM:\\s+(\\d+) kB', _s).group(1)) * 1024)\n")
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.run([sys.executable, "-c", code + tail], capture_output=True, text=True,
                          timeout=timeout, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"child process failed ({proc.returncode}):\n{proc.stderr[-4000:]}")
    lines = proc.stdout.strip().splitlines()
    peak = int(lines[-1].split()[1])
    return "\n".join(lines[:-1]), peak


def verdict(ok: bool) -> str:
    return "**PASS**" if ok else "**FAIL**"


def fmt_s(t: float) -> str:
    """Seconds in a readable unit."""
    if t >= 1:
        return f"{t:.3g} s"
    if t >= 1e-3:
        return f"{t * 1e3:.3g} ms"
    return f"{t * 1e6:.3g} µs"


def max_rel(a, b) -> float:
    """Largest relative difference |a - b| / |b|."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b) / np.abs(b)))


# ------------------------------------------------- (a) the report's MATLAB loop
def report_matrices(m_s, m_u, c_s, d_s, c_t):
    """Af, Bf, C1f, D1f, C3f, D3f of the report's Listing 2 (d_t = 0, state [z_u z_s z_u' z_s'])."""
    Af = np.array([[0, 0, 1, 0],
                   [0, 0, 0, 1],
                   [-(c_t + c_s) / m_u, c_s / m_u, -d_s / m_u, d_s / m_u],
                   [c_s / m_s, -c_s / m_s, d_s / m_s, -d_s / m_s]])
    Bf = np.array([[0.0], [0.0], [c_t / m_u], [0.0]])
    C1f = np.array([[c_s / m_s, -c_s / m_s, d_s / m_s, -d_s / m_s]])
    D1f = 0.0
    C3f = np.array([[-c_t, 0.0, 0.0, 0.0]])
    D3f = c_t
    return Af, Bf, C1f, D1f, C3f, D3f


def report_loop(corner, stiffness, damping, severity, waviness, speed, designs=None):
    """The report's Task 2.2 MATLAB loop (Listing 2, ll. 21-24 and 100-155), ported literally.

    For every design: rebuild A and C, then for every frequency two 4x4
    inverses ``C inv(j omega I - A) B + D`` (one per output), then the PSD
    loop and the Riemann-sum loop.  Scalar Python loops, as in the MATLAB.

    Parameters
    ----------
    corner : dict
        sprung_mass, unsprung_mass, tyre_stiffness [SI] (tyre damping must be 0,
        the report's model).
    stiffness, damping : 1-D arrays
        [N/m], [Ns/m]; the design grid is their outer product.
    designs : sequence of (i1, i2), optional
        Evaluate only these index pairs (for timing a subset).

    Returns
    -------
    rms_acc, rms_force : 2-D arrays (len(stiffness), len(damping))
        NaN where a design was not evaluated.
    """
    if corner.get("tyre_damping", 0.0) != 0.0:
        raise ValueError("the report's loop has no tyre damping")
    m_s, m_u, c_t = corner["sprung_mass"], corner["unsprung_mass"], corner["tyre_stiffness"]
    angularFrequencyVector, deltaAngularFrequency = report_rule()
    n = len(angularFrequencyVector)
    roadSpectrum = np.zeros((n, 1))
    for i in range(n):
        roadSpectrum[i, :] = speed ** (waviness - 1) * severity * \
            angularFrequencyVector[i] ** (-waviness)
    rmsAcceleration = np.full((len(stiffness), len(damping)), np.nan)
    rmsForce = np.full((len(stiffness), len(damping)), np.nan)
    if designs is None:
        designs = [(i1, i2) for i1 in range(len(stiffness)) for i2 in range(len(damping))]
    eye4 = np.eye(4)
    for ind1, ind2 in designs:
        Af, Bf, C1f, D1f, C3f, D3f = report_matrices(m_s, m_u, stiffness[ind1], damping[ind2],
                                                     c_t)
        tfRide = np.zeros((n, 1), dtype=complex)
        tfForce = np.zeros((n, 1), dtype=complex)
        for j in range(n):
            tfRide[j, :] = C1f @ np.linalg.inv(1j * angularFrequencyVector[j] * eye4 - Af) \
                @ Bf + D1f
            tfForce[j, :] = C3f @ np.linalg.inv(1j * angularFrequencyVector[j] * eye4 - Af) \
                @ Bf + D3f
        psdAcceleration = np.zeros((n, 1))
        psdForce = np.zeros((n, 1))
        for m in range(n):
            psdAcceleration[m, :] = abs(tfRide[m, 0]) ** 2 * roadSpectrum[m, 0]
            psdForce[m, :] = abs(tfForce[m, 0]) ** 2 * roadSpectrum[m, 0]
        msAcceleration = 0.0
        msForce = 0.0
        for k in range(n):
            msAcceleration = msAcceleration + psdAcceleration[k, 0] * deltaAngularFrequency
            msForce = msForce + psdForce[k, 0] * deltaAngularFrequency
        rmsAcceleration[ind1, ind2] = np.sqrt(msAcceleration)
        rmsForce[ind1, ind2] = np.sqrt(msForce)
    return rmsAcceleration, rmsForce


def subset_designs(n1, n2, count):
    """``count`` index pairs spread evenly over an n1 x n2 grid (for timing a subset)."""
    flat = np.unique(np.linspace(0, n1 * n2 - 1, count).round().astype(int))
    return [(int(k // n2), int(k % n2)) for k in flat]


# ------------------------------------------------ (b) python-control per design
def control_loop(corner, stiffness, damping, severity, waviness, speed, designs=None):
    """python-control ``frequency_response`` of the two-output state space, per design.

    Same arguments and returns as :func:`report_loop`.
    """
    import control

    m_s, m_u, c_t = corner["sprung_mass"], corner["unsprung_mass"], corner["tyre_stiffness"]
    omega, d_omega = report_rule()
    g = road_psd(omega, severity, waviness, speed)
    rms_a = np.full((len(stiffness), len(damping)), np.nan)
    rms_f = np.full_like(rms_a, np.nan)
    if designs is None:
        designs = [(i1, i2) for i1 in range(len(stiffness)) for i2 in range(len(damping))]
    for i1, i2 in designs:
        A, B, C1, D1, C3, D3 = report_matrices(m_s, m_u, stiffness[i1], damping[i2], c_t)
        sys_ = control.ss(A, B, np.vstack([C1, C3]), np.array([[D1], [D3]]))
        resp = control.frequency_response(sys_, omega)
        h = np.asarray(resp.frdata)  # (2 outputs, 1 input, n)
        ms = np.sum(np.abs(h[:, 0, :]) ** 2 * g, axis=-1) * d_omega
        rms_a[i1, i2], rms_f[i1, i2] = np.sqrt(ms)
    return rms_a, rms_f


# ------------------------------------------------ (c) scipy.signal.freqresp
def scipy_loop(corner, stiffness, damping, severity, waviness, speed, designs=None):
    """``scipy.signal.freqresp`` of each output's state space (SISO only), per design.

    scipy converts the state space to zeros/poles/gain internally.  Same
    arguments and returns as :func:`report_loop`.
    """
    from scipy import signal

    m_s, m_u, c_t = corner["sprung_mass"], corner["unsprung_mass"], corner["tyre_stiffness"]
    omega, d_omega = report_rule()
    g = road_psd(omega, severity, waviness, speed)
    rms_a = np.full((len(stiffness), len(damping)), np.nan)
    rms_f = np.full_like(rms_a, np.nan)
    if designs is None:
        designs = [(i1, i2) for i1 in range(len(stiffness)) for i2 in range(len(damping))]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", signal.BadCoefficients)
        for i1, i2 in designs:
            A, B, C1, D1, C3, D3 = report_matrices(m_s, m_u, stiffness[i1], damping[i2], c_t)
            _, h1 = signal.freqresp(signal.StateSpace(A, B, C1, [[D1]]), w=omega)
            _, h3 = signal.freqresp(signal.StateSpace(A, B, C3, [[D3]]), w=omega)
            rms_a[i1, i2] = np.sqrt(np.sum(np.abs(h1) ** 2 * g) * d_omega)
            rms_f[i1, i2] = np.sqrt(np.sum(np.abs(h3) ** 2 * g) * d_omega)
    return rms_a, rms_f


# ------------------------------------------------ (d) vectorised numpy closed form
def numpy_closed_form_h2(corner, c_s, d_s, omega):
    """|H|^2 of sprung_accel, tyre_force, travel, vectorised (complex numpy).

    ``c_s``, ``d_s`` broadcast against each other; ``omega`` is appended as
    the last axis.  Returns a dict of real arrays.
    """
    m_s, m_u = corner["sprung_mass"], corner["unsprung_mass"]
    c_t, d_t = corner["tyre_stiffness"], corner.get("tyre_damping", 0.0)
    c_s = np.asarray(c_s, dtype=float)[..., None]
    d_s = np.asarray(d_s, dtype=float)[..., None]
    s = 1j * np.asarray(omega, dtype=float)
    s2 = s * s
    P = c_s + d_s * s
    T = c_t + d_t * s
    delta = m_s * m_u * s2 * s2 + ((m_s + m_u) * P + m_s * T) * s2 + T * P
    h_a = s2 * T * P / delta
    h_f = s2 * T * (m_s * m_u * s2 + (m_s + m_u) * P) / delta
    h_t = m_s * s2 * T / delta
    return {"sprung_accel": np.abs(h_a) ** 2, "tyre_force": np.abs(h_f) ** 2,
            "travel": np.abs(h_t) ** 2}


def numpy_task22(corner, stiffness, damping, severity, waviness, speed):
    """Task 2.2 with a vectorised numpy closed form over (stiffness, damping, frequency)."""
    omega, d_omega = report_rule()
    g = road_psd(omega, severity, waviness, speed) * d_omega
    h2 = numpy_closed_form_h2(corner, stiffness[:, None], damping[None, :], omega)
    return np.sqrt(h2["sprung_accel"] @ g), np.sqrt(h2["tyre_force"] @ g)


# ------------------------------------------------ (e) hand-written numba loops
_NUMBA = {}


def _numba_kernels():
    """Compile (once per process) and return the numba kernels.

    The loop evaluates |H|^2 in real arithmetic: with s = j omega,
    P = c_s + j d_s omega, T = c_t + j d_t omega,
    Delta = m_s m_u omega^4 - omega^2 ((m_s + m_u) P + m_s T) + T P and
    |H_acc|^2 = omega^4 |T|^2 |P|^2 / |Delta|^2,
    |H_F|^2 = omega^4 |T|^2 |(m_s + m_u) P - m_s m_u omega^2|^2 / |Delta|^2,
    |H_travel|^2 = m_s^2 omega^4 |T|^2 / |Delta|^2 — one division per node.

    Built with ``fastmath=True`` and ``error_model="numpy"`` (no
    ZeroDivisionError check per division): without the latter LLVM does not
    vectorise the inner loop and the serial loop is about 4x slower.  Each
    kernel exists serial and with ``parallel=True`` (``prange`` over designs).
    """
    if _NUMBA:
        return _NUMBA
    import numba

    @numba.njit(inline="always", error_model="numpy")
    def h2_all(m_s, m_u, c_s, d_s, c_t, d_t, w):
        w2 = w * w
        pr, pi = c_s, d_s * w
        tr, ti = c_t, d_t * w
        # Delta = m_s m_u w^4 - w^2 ((m_s + m_u) P + m_s T) + T P
        dr = m_s * m_u * w2 * w2 - w2 * ((m_s + m_u) * pr + m_s * tr) + (tr * pr - ti * pi)
        di = -w2 * ((m_s + m_u) * pi + m_s * ti) + (tr * pi + ti * pr)
        inv_d2 = 1.0 / (dr * dr + di * di)
        t2w4 = (tr * tr + ti * ti) * w2 * w2 * inv_d2
        fr = (m_s + m_u) * pr - m_s * m_u * w2
        fi = (m_s + m_u) * pi
        return (t2w4 * (pr * pr + pi * pi), t2w4 * (fr * fr + fi * fi), t2w4 * m_s * m_s)

    def task22(m_s, m_u, c_t, d_t, c_s, d_s, omega, gdw, out_a, out_f):
        # c_s, d_s: flat design arrays; gdw = G(omega_i) * weight_i
        for k in numba.prange(c_s.shape[0]):
            sa = 0.0
            sf = 0.0
            for i in range(omega.shape[0]):
                ha, hf, _ht = h2_all(m_s, m_u, c_s[k], d_s[k], c_t, d_t, omega[i])
                sa += ha * gdw[i]
                sf += hf * gdw[i]
            out_a[k] = np.sqrt(sa)
            out_f[k] = np.sqrt(sf)

    def grid_brute(m_s, m_u, c_t, d_t, c_s, d_s, omega, gdw, wk2, out):
        # every (design k, road-speed j) on every node i: H recomputed each time
        # gdw[j, i] = G_j(omega_i) * weight_i; out[k, j, 0..3] = acc, acc_wk, force, travel
        for k in numba.prange(c_s.shape[0]):
            for j in range(gdw.shape[0]):
                sa = 0.0
                sw = 0.0
                sf = 0.0
                st = 0.0
                for i in range(omega.shape[0]):
                    ha, hf, ht = h2_all(m_s, m_u, c_s[k], d_s[k], c_t, d_t, omega[i])
                    g = gdw[j, i]
                    sa += ha * g
                    sw += ha * wk2[i] * g
                    sf += hf * g
                    st += ht * g
                out[k, j, 0] = np.sqrt(sa)
                out[k, j, 1] = np.sqrt(sw)
                out[k, j, 2] = np.sqrt(sf)
                out[k, j, 3] = np.sqrt(st)

    for name, fn in (("task22", task22), ("grid_brute", grid_brute)):
        _NUMBA[name] = numba.njit(fn, fastmath=True, error_model="numpy")
        _NUMBA[name + "_parallel"] = numba.njit(fn, fastmath=True, parallel=True,
                                                error_model="numpy")
    return _NUMBA


def numba_task22(corner, stiffness, damping, severity, waviness, speed, parallel=False):
    """Task 2.2 with the hand-written numba loop; returns (rms_acc, rms_force) 2-D."""
    k = _numba_kernels()["task22_parallel" if parallel else "task22"]
    omega, d_omega = report_rule()
    gdw = road_psd(omega, severity, waviness, speed) * d_omega
    cs, ds = np.meshgrid(stiffness, damping, indexing="ij")
    out_a = np.empty(cs.size)
    out_f = np.empty(cs.size)
    k(corner["sprung_mass"], corner["unsprung_mass"], corner["tyre_stiffness"],
      corner.get("tyre_damping", 0.0), cs.ravel(), ds.ravel(), omega, gdw, out_a, out_f)
    return out_a.reshape(cs.shape), out_f.reshape(cs.shape)


def wk_magnitude_squared(f_hz):
    """|Wk(j 2 pi f)|^2, written here from ISO 2631-1 Annex A (independent of suspopt).

    Wk = H_h H_l H_t H_s with p = j omega, f1 = 0.4, f2 = 100, f3 = f4 = 12.5 Hz,
    Q4 = 0.63, f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91 (Table A.2):
    H_h = 1/(1 + sqrt2 w1/p + (w1/p)^2), H_l = 1/(1 + sqrt2 p/w2 + (p/w2)^2),
    H_t = (1 + p/w3)/(1 + p/(Q4 w4) + (p/w4)^2),
    H_s = (1 + p/(Q5 w5) + (p/w5)^2)/(1 + p/(Q6 w6) + (p/w6)^2) (w5/w6)^2.
    """
    w1, w2, w3, w4, w5, w6 = (2 * np.pi * f for f in (0.4, 100.0, 12.5, 12.5, 2.37, 3.35))
    q4, q5, q6 = 0.63, 0.91, 0.91
    p = 2j * np.pi * np.asarray(f_hz, dtype=float)
    h = 1 / (1 + np.sqrt(2) * w1 / p + (w1 / p) ** 2)
    h = h / (1 + np.sqrt(2) * p / w2 + (p / w2) ** 2)
    h = h * (1 + p / w3) / (1 + p / (q4 * w4) + (p / w4) ** 2)
    h = h * (1 + p / (q5 * w5) + (p / w5) ** 2) / (1 + p / (q6 * w6) + (p / w6) ** 2) \
        * (w5 / w6) ** 2
    return np.abs(h) ** 2


GRID_METRICS = ("sprung_accel_rms", "sprung_accel_wk_rms", "tyre_force_rms", "travel_rms")


def numba_grid(corner, c_s, d_s, speeds, roads, parallel=True):
    """Brute-force rms of the four metrics for every (design, road, speed), report's rule.

    Parameters
    ----------
    c_s, d_s : 1-D arrays of equal length
        The designs (flattened) [N/m], [Ns/m].
    speeds : 1-D array [m/s]
    roads : dict name -> (severity, waviness)
    parallel : bool
        Use the ``prange`` (multi-threaded) build.

    Returns
    -------
    ndarray (n_designs, n_roads, n_speeds, 4): the metrics in :data:`GRID_METRICS` order.
    """
    k = _numba_kernels()["grid_brute" + ("_parallel" if parallel else "")]
    omega, d_omega = report_rule()
    gdw = np.array([road_psd(omega, sev, wav, v) * d_omega
                    for sev, wav in roads.values() for v in speeds])
    wk2 = wk_magnitude_squared(omega / (2 * np.pi))
    out = np.empty((len(c_s), gdw.shape[0], 4))
    k(corner["sprung_mass"], corner["unsprung_mass"], corner["tyre_stiffness"],
      corner.get("tyre_damping", 0.0), np.ascontiguousarray(c_s, dtype=float),
      np.ascontiguousarray(d_s, dtype=float), omega, gdw, wk2, out)
    return out.reshape(len(c_s), len(roads), len(speeds), 4)


def numba_threads() -> int:
    import numba

    return int(numba.get_num_threads())


# ------------------------------------------------------------------ suspopt glue
def have_sweep() -> bool:
    """True once ``so.sweep`` (:mod:`suspopt.sweeps.grid`) is importable."""
    import suspopt as so

    try:
        so.sweep  # noqa: B018
    except (ImportError, AttributeError):
        return False
    return True


def frame_values(df, column, **axes):
    """Values of ``column`` of a sweep DataFrame on the Cartesian grid of ``axes``.

    ``axes`` maps column name -> 1-D values (in the order of the result's
    dimensions); returns an array of shape ``tuple(len(v) for v in axes.values())``.
    """
    names = list(axes)
    idx = df.set_index(names)[column]
    mesh = np.meshgrid(*axes.values(), indexing="ij")
    import pandas as pd

    key = pd.MultiIndex.from_arrays([m.ravel() for m in mesh], names=names)
    return idx.reindex(key).to_numpy().reshape(mesh[0].shape)


# ------------------------------------------------------------------ the large grid
def grid_axes(quick=False):
    """Axes of the large benchmark grid: (stiffness [N/m], damping [Ns/m], speeds [m/s]).

    Full: 200 x 200 designs of the family c_s 15-62 kN/m, d_s 1-9 kNs/m, 20
    speeds 5-30 m/s (x 3 reference roads = 2.4 M rows).  Quick: 10 x 10 x 4.
    """
    n, m = (10, 4) if quick else (200, 20)
    return (np.linspace(15e3, 62e3, n), np.linspace(1e3, 9e3, n), np.linspace(5.0, 30.0, m))


def grid_frame(values, stiffness, damping, speeds, road_names):
    """Tidy DataFrame of a (stiffness, damping, road, speed, metric) array (brute-force side).

    Columns: spring_stiffness, damping, road (categorical), speed and the
    :data:`GRID_METRICS`, one row per combination (stiffness slowest).
    """
    import pandas as pd

    ns, nd, nr, nv = len(stiffness), len(damping), len(road_names), len(speeds)
    rows = ns * nd * nr * nv
    cols = {
        "spring_stiffness": np.repeat(stiffness, nd * nr * nv),
        "damping": np.tile(np.repeat(damping, nr * nv), ns),
        "road": pd.Categorical.from_codes(np.tile(np.repeat(np.arange(nr), nv), ns * nd),
                                          categories=list(road_names)),
        "speed": np.tile(speeds, ns * nd * nr),
    }
    flat = np.asarray(values).reshape(rows, len(GRID_METRICS))
    for j, name in enumerate(GRID_METRICS):
        cols[name] = flat[:, j]
    return pd.DataFrame(cols)


def suspopt_grid_code(quick: bool, method: str, repeats: int = 1, grid_expr: str = "None") -> str:
    """Source of a child process that builds the large grid's DataFrame with suspopt.

    ``method`` "sweep" calls ``so.sweep``; "rms" is the stand-in used before
    sweep existed (``so.rms`` on a broadcast batch at 1 m/s, scaled by
    v^(w-1) per road, then a DataFrame).  The child prints one JSON line:
    cold (first call, compilation included) and warm (best later call) wall
    times [s], rows, columns and the DataFrame's own size [bytes].
    """
    return f"""
import json, time, gc, sys
import numpy as np
import suspopt as so
sys.path.insert(0, {str(_HERE)!r})
import baselines as B
stiffness, damping, speeds = B.grid_axes({quick!r})
roads = {{name: so.PowerLawRoad(severity=s, waviness=w) for name, (s, w) in
         B.REFERENCE_ROADS.items()}}
qc = so.reference_car().corner("front")
grid = {grid_expr}

def build():
    if {method!r} == "sweep":
        return so.sweep(qc, road=roads, speed=speeds,
                        output=("sprung_accel", "tyre_force", "travel"), weighting="Wk",
                        grid=grid, progress=False, spring_stiffness=stiffness, damping=damping)
    batch = qc.replace(spring_stiffness=stiffness[:, None, None], damping=damping[None, :, None])
    sev = np.array([s for s, _ in B.REFERENCE_ROADS.values()])
    wav = np.array([w for _, w in B.REFERENCE_ROADS.values()])
    road = so.PowerLawRoad(severity=sev[None, None, :], waviness=wav[None, None, :])
    ms = so.mean_square(batch, road, 1.0, ("sprung_accel", "tyre_force", "travel"), grid=grid)
    mw = so.mean_square(batch, road, 1.0, "sprung_accel", grid=grid, weighting="Wk")
    scale = speeds[None, None, None, :] ** (wav[None, None, :, None] - 1.0)
    vals = np.stack([ms["sprung_accel"][..., None] * scale, mw[..., None] * scale,
                     ms["tyre_force"][..., None] * scale, ms["travel"][..., None] * scale], -1)
    return B.grid_frame(np.sqrt(vals), stiffness, damping, speeds, list(B.REFERENCE_ROADS))

t0 = time.perf_counter(); df = build(); cold = time.perf_counter() - t0
rows, cols, nbytes = len(df), list(df.columns), int(df.memory_usage(deep=True).sum())
warm = []
# warm: the kernels compiled, but no refined rule kept from an earlier call (the rule
# cache, where this version has one, is emptied: a new sweep's designs would miss it)
rules = getattr(__import__("suspopt.spectra.grid", fromlist=["grid"]), "resonance_rule", None)
for _ in range({repeats}):
    del df; gc.collect()
    if rules is not None:
        rules.cache_clear()
    t0 = time.perf_counter(); df = build(); warm.append(time.perf_counter() - t0)
idx = np.linspace(0, len(df) - 1, 25).round().astype(int)
sample = df.iloc[idx].astype({{"road": str}}).to_dict("records")
print(json.dumps(dict(cold=cold, warm=min(warm) if warm else None, rows=rows, columns=cols,
                      nbytes=nbytes, sample=sample)))
"""


def check_rows(records, grid):
    """Largest relative difference of sweep rows from a float64 numpy evaluation.

    ``records``: rows (dicts with spring_stiffness, damping, road, speed and
    the :data:`GRID_METRICS`) of the front corner on the reference roads;
    ``grid``: the FrequencyGrid they were computed on (its nodes and weights
    are used here with the numpy closed form and this module's Wk).
    """
    corner = front_corner()
    omega, wts = np.asarray(grid.omega), np.asarray(grid.weights)
    wk2 = wk_magnitude_squared(omega / (2 * np.pi))
    worst = 0.0
    for r in records:
        sev, wav = REFERENCE_ROADS[r["road"]]
        q = road_psd(omega, sev, wav, r["speed"]) * wts
        h2 = numpy_closed_form_h2(corner, r["spring_stiffness"], r["damping"], omega)
        ref = {"sprung_accel_rms": h2["sprung_accel"] @ q,
               "sprung_accel_wk_rms": (h2["sprung_accel"] * wk2) @ q,
               "tyre_force_rms": h2["tyre_force"] @ q, "travel_rms": h2["travel"] @ q}
        for m, v in ref.items():
            v = np.sqrt(float(np.squeeze(v)))
            worst = max(worst, abs(r[m] - v) / v)
    return worst
