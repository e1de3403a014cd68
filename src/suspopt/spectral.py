"""Frequency-domain quadrature: response PSDs, mean squares and rms values.

The response PSD of an output y to the road (the report's Eq. 25, with an
optional ISO 2631-1 weighting W) is::

    G_y(omega) = |W(omega)|^2 |H(j omega)|^2 G_zr(omega; v)      [unit^2 / (rad/s)]

and its mean square is the integral over the frequency band (Eq. 26)::

    E[y^2] = integral G_y(omega) d omega  ~=  sum_i G_y(omega_i) w_i

A :class:`FrequencyGrid` holds the nodes and weights w_i [rad/s] of one rule.
:meth:`FrequencyGrid.uniform` is the report's Riemann sum exactly;
:meth:`FrequencyGrid.default` is Gauss-Legendre on graded log-spaced panels
(256 nodes, mean squares within ~1e-12 of adaptive quadrature on the
reference design family).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from ._jax import jax, jnp
from .errors import SuspoptError, check_positive
from .iso2631 import WEIGHTINGS, weighting_magnitude_squared
from .quarter_car import (
    NUMERATOR_TERMS,
    check_output,
    combine_moments,
    gain_node_factor,
    gain_numerator,
    gain_squared,
    inverse_delta_squared,
    moment_columns,
)
from .vehicle import QuarterCar

__all__ = ["FrequencyGrid", "response_psd", "mean_square", "rms", "normalise_outputs",
           "default_grid", "psd_kernel", "DEFAULT_ZONES", "mean_squares", "batch_shape",
           "road_batch_shape", "check_weighting"]


@dataclasses.dataclass(frozen=True, eq=False)
class FrequencyGrid:
    """Quadrature nodes and weights over a frequency band.

    Attributes
    ----------
    freq_hz : ndarray
        Nodes [Hz].
    weights : ndarray
        Weights [rad/s]: a mean square is ``sum(S(omega_i) * weights_i)``.
    name : str
        Short description of the rule.
    """

    freq_hz: np.ndarray
    weights: np.ndarray
    name: str = "custom"

    def __post_init__(self):
        f = np.asarray(self.freq_hz, dtype=np.float64)
        w = np.asarray(self.weights, dtype=np.float64)
        if f.ndim != 1 or f.shape != w.shape or f.size == 0:
            raise SuspoptError(f"FrequencyGrid needs 1-D freq_hz and weights of one length, "
                               f"got shapes {f.shape} and {w.shape}")
        check_positive("FrequencyGrid.freq_hz", f, " [Hz]")
        if not np.all(np.isfinite(w)) or np.any(w < 0):
            raise SuspoptError("FrequencyGrid.weights must be finite and >= 0 [rad/s]")
        f.setflags(write=False)
        w.setflags(write=False)
        object.__setattr__(self, "freq_hz", f)
        object.__setattr__(self, "weights", w)

    @property
    def omega(self) -> np.ndarray:
        """Nodes as angular frequency [rad/s]."""
        return 2.0 * np.pi * self.freq_hz

    @property
    def size(self) -> int:
        """Number of nodes."""
        return int(self.freq_hz.size)

    def __len__(self) -> int:
        return self.size

    @classmethod
    def uniform(cls, f_min: float = 0.1, f_max: float = 50.0, df: float = 0.01) -> FrequencyGrid:
        """The report's rule: nodes f_min:df:f_max [Hz], every weight d_omega = 2 pi df.

        This is the plain Riemann sum of the report's Eq. 26 and Listing 2
        (both ends included; 4991 nodes for the defaults), reproduced exactly.
        """
        check_positive("f_min", f_min, " [Hz]")
        check_positive("df", df, " [Hz]")
        if not f_max > f_min:
            raise SuspoptError(f"f_max = {f_max!r} Hz must exceed f_min = {f_min!r} Hz")
        n = int(np.floor((f_max - f_min) / df + 1e-9)) + 1
        f = f_min + df * np.arange(n)
        w = np.full(n, 2.0 * np.pi * df)
        return cls(f, w, name=f"uniform {f_min:g}:{df:g}:{f_max:g} Hz (Riemann)")

    @classmethod
    def gauss_log(cls, f_min: float = 0.1, f_max: float = 50.0, panels: int = 40,
                  nodes_per_panel: int = 12) -> FrequencyGrid:
        """Gauss-Legendre rule on panels equally spaced in log frequency.

        integral S(omega) d omega = integral S(e^u) e^u du, u = ln omega, with
        ``nodes_per_panel`` Gauss-Legendre nodes on each of ``panels`` equal
        panels of u over [ln omega_min, ln omega_max].
        """
        check_positive("f_min", f_min, " [Hz]")
        if not f_max > f_min:
            raise SuspoptError(f"f_max = {f_max!r} Hz must exceed f_min = {f_min!r} Hz")
        if int(panels) < 1 or int(nodes_per_panel) < 1:
            raise SuspoptError("panels and nodes_per_panel must be >= 1")
        x, wx = np.polynomial.legendre.leggauss(int(nodes_per_panel))
        edges = np.linspace(np.log(2 * np.pi * f_min), np.log(2 * np.pi * f_max),
                            int(panels) + 1)
        half = 0.5 * np.diff(edges)[:, None]
        mid = 0.5 * (edges[1:] + edges[:-1])[:, None]
        u = (mid + half * x[None, :]).ravel()
        wu = (half * wx[None, :]).ravel()
        omega = np.exp(u)
        return cls(omega / (2 * np.pi), wu * omega,
                   name=f"Gauss-Legendre {panels}x{nodes_per_panel} log panels "
                        f"{f_min:g}-{f_max:g} Hz")

    @classmethod
    def graded(cls, edges_hz, panels, nodes_per_panel: int = 16, name: str | None = None
               ) -> FrequencyGrid:
        """Gauss-Legendre on log panels whose density changes from zone to zone.

        Zone k spans [edges_hz[k], edges_hz[k+1]] [Hz] and is cut into
        ``panels[k]`` panels of equal width in ln f, each carrying
        ``nodes_per_panel`` Gauss-Legendre nodes (the substitution of
        :meth:`gauss_log`).
        """
        e = np.asarray(edges_hz, dtype=np.float64)
        k = np.asarray(panels)
        check_positive("edges_hz", e, " [Hz]")
        if e.ndim != 1 or e.size < 2 or np.any(np.diff(e) <= 0):
            raise SuspoptError(f"edges_hz = {e.tolist()!r} must be increasing (>= 2 values) [Hz]")
        if k.shape != (e.size - 1,) or np.any(k < 1) or not np.all(k == np.round(k)):
            raise SuspoptError(f"panels = {k.tolist()!r} must be one whole count >= 1 per zone")
        if int(nodes_per_panel) < 1:
            raise SuspoptError("nodes_per_panel must be >= 1")
        x, wx = np.polynomial.legendre.leggauss(int(nodes_per_panel))
        lo = np.log(2 * np.pi * e)
        cuts = np.concatenate([np.linspace(lo[i], lo[i + 1], int(k[i]) + 1)[:-1]
                               for i in range(k.size)] + [lo[-1:]])
        half = 0.5 * np.diff(cuts)[:, None]
        mid = 0.5 * (cuts[1:] + cuts[:-1])[:, None]
        omega = np.exp((mid + half * x[None, :]).ravel())
        wu = (half * wx[None, :]).ravel()
        if name is None:
            name = (f"Gauss-Legendre {int(k.sum())}x{int(nodes_per_panel)} graded log panels "
                    f"{e[0]:g}-{e[-1]:g} Hz")
        return cls(omega / (2 * np.pi), wu * omega, name=name)

    @classmethod
    def default(cls, f_min: float = 0.1, f_max: float = 50.0) -> FrequencyGrid:
        """The package's accurate default rule over [f_min, f_max] [Hz]: 256 nodes.

        Gauss-Legendre, 16 nodes per panel, on panels equally spaced in ln f
        within five zones whose panel density follows where lightly damped
        resonances can sit (:data:`DEFAULT_ZONES`)::

            zone [Hz]   0.1-0.5   0.5-2.5   2.5-10   10-16   16-50
            panels         1        10        2        2       1     (16 x 16 = 256 nodes)

        The body-bounce band 0.5-2.5 Hz holds the sharpest peaks (damping
        ratio down to 0.06 at d_s = 1 kNs/m, c_s = 62 kN/m); wheel hop
        (11-13 Hz, ratio >= 0.14) is the next.  A panel of width h in ln f
        integrates a peak of damping ratio zeta (a pole at distance ~zeta from
        the real ln-f axis) with an error falling like rho^(-32), rho the
        Bernstein-ellipse parameter of zeta / (h/2).

        Measured accuracy (tests/test_grid_accuracy.py and the issue note):
        over the design family c_s 15-62 kN/m, d_s 1-9 kNs/m, m_s 502.5 and
        335 kg, m_u 46.25 kg, c_t 230 kN/m, the three reference roads
        (w = 3, 2.5, 2; the relative error does not depend on speed on a
        power-law road) and every output plus Wk-weighted acceleration, the
        worst relative error of the mean square against adaptive quadrature
        (scipy.integrate.quad, breakpoints at the resonances, and a 16 000-node
        reference rule) is 3.0e-13 (3000 random designs; 2.8e-12 on a 25 x 25
        lattice including the corners); with m_s anywhere in 250-700 kg it is
        1.5e-10.  The former rule (40 x 12 = 480 uniform log panels) reached
        6.7e-9, 20 x 12 = 240 nodes 2.1e-5.

        Outside the family the peaks sharpen and the error grows: d_s 9-20
        kNs/m 6.8e-8, d_s 0.5-1 kNs/m 4.5e-7, d_s 0.2-0.5 kNs/m (damping ratio
        down to ~0.01) 4e-3.  For such lightly damped designs use a finer rule,
        e.g. ``FrequencyGrid.gauss_log(0.1, 50, 160, 16)`` (2560 nodes: 1.9e-10
        there; 80 x 16 gives 3.8e-5).

        For another band the zones are clipped to [f_min, f_max], each keeping
        its panel density per unit of ln f (at least one panel per zone);
        beyond 0.1 or 50 Hz the end zones' densities continue.
        """
        check_positive("f_min", f_min, " [Hz]")
        check_positive("f_max", f_max, " [Hz]")
        if not f_max > f_min:
            raise SuspoptError(f"f_max = {f_max!r} Hz must exceed f_min = {f_min!r} Hz")
        z_edges = np.array([e for e, _ in DEFAULT_ZONES] + [DEFAULT_ZONES_END])
        density = np.array([k for _, k in DEFAULT_ZONES]) / np.diff(np.log(z_edges))
        inner = z_edges[1:-1]
        edges = np.concatenate([[f_min], inner[(inner > f_min) & (inner < f_max)], [f_max]])
        zone = np.clip(np.searchsorted(z_edges, 0.5 * (edges[1:] + edges[:-1])) - 1, 0,
                       len(DEFAULT_ZONES) - 1)
        panels = np.maximum(1, np.ceil(density[zone] * np.diff(np.log(edges)) - 1e-6))
        return cls.graded(edges, panels.astype(int), DEFAULT_NODES_PER_PANEL,
                          name=f"default: Gauss-Legendre {int(panels.sum())}x"
                               f"{DEFAULT_NODES_PER_PANEL} graded log panels "
                               f"{f_min:g}-{f_max:g} Hz")


#: Zones of the default rule: (lower edge [Hz], panels over 0.1-50 Hz); see FrequencyGrid.default.
DEFAULT_ZONES = ((0.1, 1), (0.5, 10), (2.5, 2), (10.0, 2), (16.0, 1))
DEFAULT_ZONES_END = 50.0
DEFAULT_NODES_PER_PANEL = 16


_DEFAULT_GRID: FrequencyGrid | None = None


def default_grid() -> FrequencyGrid:
    """The cached :meth:`FrequencyGrid.default` over 0.1-50 Hz."""
    global _DEFAULT_GRID
    if _DEFAULT_GRID is None:
        _DEFAULT_GRID = FrequencyGrid.default()
    return _DEFAULT_GRID


def normalise_outputs(output) -> tuple[tuple[str, ...], bool]:
    """Return (tuple of checked output names, whether a single name was given)."""
    if isinstance(output, str):
        return (check_output(output),), True
    try:
        names = tuple(output)
    except TypeError:
        raise SuspoptError(f"output = {output!r} must be a name or a sequence of names") from None
    if not names:
        raise SuspoptError("output is empty; give at least one output name")
    return tuple(check_output(n) for n in names), False


def check_weighting(weighting) -> str | None:
    """Validate a weighting name (None allowed)."""
    if weighting is not None and weighting not in WEIGHTINGS:
        raise SuspoptError(f"weighting = {weighting!r} is not known; allowed: None, "
                           f"{', '.join(WEIGHTINGS)}")
    return weighting


def _trailing(x, n=1):
    x = jnp.asarray(x, dtype=jnp.float64)
    return x.reshape(x.shape + (1,) * n)


def psd_kernel(qc, road, speed, omega, outputs, weighting):
    """Response PSDs on ``omega`` (last axis), one array per output (pure jax).

    G_y = |W|^2 |H(j omega)|^2 G_zr(omega; v) (Eq. 25), with |H|^2 from
    :func:`~suspopt.quarter_car.gain_squared` (real arithmetic).  Weighting (if
    any) applies to ``sprung_accel`` only.
    """
    qc_e = jax.tree_util.tree_map(_trailing, qc)
    road_e = jax.tree_util.tree_map(_trailing, road)
    omega = jnp.asarray(omega, dtype=jnp.float64)
    g_road = road_e.psd(omega, _trailing(speed))
    out = []
    for name, h2 in zip(outputs, gain_squared(qc_e, omega, tuple(outputs)), strict=True):
        g = h2 * g_road
        if name == "sprung_accel" and weighting is not None:
            g = g * weighting_magnitude_squared(weighting, omega / (2 * jnp.pi))
        out.append(g)
    return out


@functools.partial(jax.jit, static_argnames=("outputs", "weighting"))
def mean_squares(qc, road, speed, omega, weights, outputs, weighting):
    """The package's one mean-square kernel: E[y^2] of each of ``outputs`` (pure jax, jitted).

    E[y^2] = sum_i |W(omega_i)|^2 |H_y(j omega_i)|^2 G_zr(omega_i; v) w_i  (the report's
    Eq. 26), in moment form: |H_y|^2 = n_y(x) N_y(x) / |Delta|^2 with x = omega^2
    (:func:`~suspopt.quarter_car.gain_numerator`), so
    E[y^2] = sum_j a_j S_j with S_j = sum_i (1/|Delta_i|^2) x_i^j n_y(x_i) |W_i|^2 G_i w_i
    (:func:`~suspopt.quarter_car.moment_columns`, :func:`~suspopt.quarter_car.combine_moments`).
    The design batch costs one division per design and node; the sums are one
    matrix product when road, speed and tyre are not batched (the usual case),
    otherwise a broadcast reduction.  Agrees with summing :func:`psd_kernel`
    to rounding (tests/test_moment_form.py).

    A kernel, not an entry point: call it from inside an ``@x64`` function (it
    is traced in whatever precision the caller runs; jit, grad and vmap go
    through it).  One compile per argument shape, ``outputs`` and ``weighting``.

    Parameters
    ----------
    qc : QuarterCar
        Designs [SI]; fields broadcast together (the batch).
    road : road pytree
        Road spectrum with ``psd(omega, speed)`` (PowerLawRoad, TabulatedRoad).
    speed : array
        Speed [m/s], broadcasting with the batch.
    omega, weights : array (N,)
        Quadrature nodes [rad/s] and weights [rad/s] (:class:`FrequencyGrid`).
    outputs : tuple of str
        Checked output names (:func:`normalise_outputs`).
    weighting : str or None
        ISO 2631-1 weighting of ``sprung_accel`` (:func:`check_weighting`).

    Returns
    -------
    tuple of arrays
        Mean square per output [unit^2], shaped like the broadcast batch.
    """
    qc_e = jax.tree_util.tree_map(_trailing, qc)
    road_e = jax.tree_util.tree_map(_trailing, road)
    omega = jnp.asarray(omega, dtype=jnp.float64)
    x = omega * omega
    q0 = road_e.psd(omega, _trailing(speed)) * weights
    inv = inverse_delta_squared(qc_e, x)
    cols = []
    for name in outputs:
        q = q0 * gain_node_factor(qc_e.tyre_stiffness, qc_e.tyre_damping, x, name)
        if name == "sprung_accel" and weighting is not None:
            q = q * weighting_magnitude_squared(weighting, omega / (2 * jnp.pi))
        cols += moment_columns(q, x, name)
    if all(c.ndim == 1 for c in cols):
        moments = inv @ jnp.stack(cols, axis=-1)
        moments = [moments[..., k] for k in range(len(cols))]
    else:
        moments = [jnp.sum(inv * c, axis=-1) for c in cols]
    out, k = [], 0
    for name in outputs:
        n = NUMERATOR_TERMS[name]
        out.append(combine_moments([jnp.asarray(a) for a in gain_numerator(qc, name)],
                                   moments[k:k + n]))
        k += n
    return tuple(out)


#: TRANSITIONAL alias of :func:`mean_squares` until pareto and trips have switched.
_mean_squares = mean_squares


def _check_speed(speed):
    check_positive("speed", speed, " [m/s]")
    return np.asarray(speed, dtype=np.float64)


def road_batch_shape(road) -> tuple:
    """Batch shape of a road: its ``batch_shape`` if it has one (tables), else its leaves'.

    A :class:`~suspopt.road.TabulatedRoad` holds its table in its leaves, so the
    leaves' shapes are not its batch; it says its own ``batch_shape``.
    """
    shape = getattr(road, "batch_shape", None)
    if shape is not None:
        return tuple(shape)
    return tuple(np.broadcast_shapes(*(np.shape(leaf)
                                       for leaf in jax.tree_util.tree_leaves(road))))


def batch_shape(qc: QuarterCar, road, speed) -> tuple:
    """The batch shape of a call: designs, road and speed broadcast together.

    The one batch-shape rule of every function that takes (qc, road, speed):
    ``np.broadcast_shapes(qc.shape, np.shape(speed), road_batch_shape(road))``.
    """
    return tuple(np.broadcast_shapes(qc.shape, np.shape(speed), road_batch_shape(road)))


#: TRANSITIONAL alias of :func:`road_batch_shape` until sweep and pareto have switched.
_road_shape = road_batch_shape


def _result(values, outputs, single, shape):
    vals = [np.broadcast_to(np.asarray(v), shape) for v in values]
    vals = [float(v) if v.ndim == 0 else np.array(v) for v in vals]
    return vals[0] if single else dict(zip(outputs, vals, strict=True))


def mean_square(qc: QuarterCar, road, speed, output="sprung_accel", grid=None, weighting=None):
    """Mean square of ``output`` on ``road`` at ``speed`` (the report's Eq. 26, squared).

    Same arguments and batching as :func:`rms`; returns [unit^2].
    """
    outputs, single = normalise_outputs(output)
    check_weighting(weighting)
    speed = _check_speed(speed)
    grid = default_grid() if grid is None else grid
    if not isinstance(grid, FrequencyGrid):
        raise SuspoptError(f"grid must be a FrequencyGrid or None, got {type(grid).__name__}")
    values = mean_squares(qc, road, speed, jnp.asarray(grid.omega), jnp.asarray(grid.weights),
                           outputs, weighting)
    shape = batch_shape(qc, road, speed)
    return _result(values, outputs, single, shape)


def rms(qc: QuarterCar, road, speed, output="sprung_accel", grid=None, weighting=None):
    """Root-mean-square response of a quarter car to a random road (Eqs. 25-26).

    rms = sqrt( sum_i |W|^2 |H(j omega_i)|^2 G_zr(omega_i; v) w_i )

    Parameters
    ----------
    qc : QuarterCar
        Parameters [SI]; any field may be an array (the result has the batch shape).
    road : PowerLawRoad or other road
        Road spectrum (fields may be arrays too).
    speed : float or array_like
        Vehicle speed [m/s], > 0; broadcasts with the batch.
    output : str or tuple of str
        "sprung_accel" [m/s^2], "travel" [m], "tyre_force" [N], "sprung_disp" [m],
        "unsprung_disp" [m]; a tuple gives a dict sharing one evaluation.
    grid : FrequencyGrid, optional
        Quadrature rule; default :meth:`FrequencyGrid.default` (0.1-50 Hz).
    weighting : str, optional
        ISO 2631-1 weighting name (e.g. "Wk") applied to ``sprung_accel`` only.

    Returns
    -------
    float, ndarray or dict
        rms value(s) in the output's unit.
    """
    ms = mean_square(qc, road, speed, output, grid, weighting)
    if isinstance(ms, dict):
        return {k: np.sqrt(v) if isinstance(v, np.ndarray) else float(np.sqrt(v))
                for k, v in ms.items()}
    return np.sqrt(ms) if isinstance(ms, np.ndarray) else float(np.sqrt(ms))


def response_psd(qc: QuarterCar, road, speed, output, f_hz, weighting=None):
    """Response PSD G_y(omega) [unit^2/(rad/s)] at frequencies ``f_hz`` [Hz] (Eq. 25).

    Shape: broadcast batch shape + ``np.shape(f_hz)``.  Weighting applies to
    ``sprung_accel`` only.
    """
    outputs, _ = normalise_outputs(output)
    check_weighting(weighting)
    speed = _check_speed(speed)
    omega = 2 * np.pi * np.asarray(f_hz, dtype=np.float64)
    (g,) = psd_kernel(qc, road, speed, jnp.asarray(omega), outputs[:1], weighting)
    return np.asarray(g)
