"""Quadrature rules over frequency: nodes and weights of a mean-square integral.

A mean square is the integral of a response PSD over a frequency band (the
report's Eq. 26)::

    E[y^2] = integral G_y(omega) d omega  ~=  sum_i G_y(omega_i) w_i

A :class:`FrequencyGrid` holds the nodes and weights w_i [rad/s] of one rule
and the band it integrates over (:attr:`FrequencyGrid.band`, [Hz]).
:meth:`FrequencyGrid.uniform` is the report's Riemann sum exactly;
:meth:`FrequencyGrid.default` is Gauss-Legendre on graded log-spaced panels
(256 nodes over the report's 0.1-50 Hz, mean squares within ~1e-12 of adaptive
quadrature on the reference design family) and, with ``f_min = 0`` and/or
``f_max = math.inf``, the whole frequency axis: Gauss-Legendre on the
exponentially mapped tails (:data:`TAIL_PANELS`).

The band is a modelling choice: every figure of the report is over 0.1-50 Hz
(the default, for reproduction); on the very rough road (w = 2) the whole
axis gives about 3 % more rms tyre force.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from ..errors import SuspoptError, check_positive
from .peaks import PEAK_TOLERANCE, WHOLE_AXIS_TOLERANCE, resolvable_half_widths

__all__ = ["FrequencyGrid", "default_grid", "check_grid", "DEFAULT_ZONES", "DEFAULT_BAND",
           "TAIL_PANELS", "TAIL_LIMITS", "graded_cuts", "rule_on_cuts", "RESONANCE_GRADING",
           "default_panels", "PHASE_PER_PANEL", "NODE_BUCKET", "default_log_cuts", "phase_pieces",
           "delay_rule_size", "max_delay", "round_delay_up", "delay_rule", "delay_cuts",
           "resonance_rule"]

#: The report's band [Hz] (Eq. 26, Listing 2): the default of every rule.
DEFAULT_BAND = (0.1, 50.0)

#: Edges of the Gauss-Legendre panels of a whole-axis tail, in u = |ln(omega / omega_edge)| [-].
TAIL_PANELS = (0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 48.0)
#: The whole-axis rule's outermost nodes [rad/s]: beyond them a convergent integrand of a
#: power-law road is below 1e-9 of the total (checked per call by spectral.mean_square).
TAIL_LIMITS = (1e-30, 1e30)


def _check_band(f_min, f_max, allow_whole_axis=False):
    """Validate a band [Hz]: 0 < f_min < f_max < inf (or 0 and inf when allowed)."""
    if allow_whole_axis:
        check_finite_or_inf = not (isinstance(f_max, int | float) and f_max == math.inf)
        if not (isinstance(f_min, int | float) and f_min == 0):
            check_positive("f_min", f_min, " [Hz] (or 0 for the whole axis)")
        if check_finite_or_inf:
            check_positive("f_max", f_max, " [Hz] (or math.inf for the whole axis)")
    else:
        check_positive("f_min", f_min, " [Hz]")
        check_positive("f_max", f_max, " [Hz] (the whole axis: FrequencyGrid.default(f_min, "
                                       "math.inf))")
    if not float(f_max) > float(f_min):
        raise SuspoptError(f"f_max = {float(f_max)!r} Hz must exceed f_min = "
                           f"{float(f_min)!r} Hz")
    return float(f_min), float(f_max)


def _tail(omega_edge, upward, limit):
    """Gauss-Legendre nodes and weights [rad/s] on [omega_edge, limit] (one tail).

    omega = omega_edge e^(+-u) maps the tail to u in [0, U], U = |ln(limit /
    omega_edge)|, where a power-law integrand decays exponentially; 16 nodes on
    each of the panels :data:`TAIL_PANELS` (clipped to U), weights omega du.
    """
    u_max = abs(math.log(limit / omega_edge))
    edges = np.array([e for e in TAIL_PANELS if e < u_max] + [u_max])
    x, wx = np.polynomial.legendre.leggauss(DEFAULT_NODES_PER_PANEL)
    half = 0.5 * np.diff(edges)[:, None]
    mid = 0.5 * (edges[1:] + edges[:-1])[:, None]
    u = (mid + half * x[None, :]).ravel()
    wu = (half * wx[None, :]).ravel()
    omega = omega_edge * np.exp(u if upward else -u)
    return omega, wu * omega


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
    band : tuple of float
        (f_min, f_max) [Hz] the rule integrates over; ``f_min = 0`` and
        ``f_max = inf`` for the whole axis.  Default: the lowest and highest node.
    """

    freq_hz: np.ndarray
    weights: np.ndarray
    name: str = "custom"
    band: tuple | None = None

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
        band = (float(f.min()), float(f.max())) if self.band is None else self.band
        try:
            lo, hi = (float(b) for b in band)
        except (TypeError, ValueError):
            raise SuspoptError(f"FrequencyGrid.band = {band!r} must be (f_min, f_max) "
                               "[Hz]") from None
        if not (0 <= lo <= hi) or math.isnan(hi):
            raise SuspoptError(f"FrequencyGrid.band = ({lo!r}, {hi!r}) must satisfy "
                               "0 <= f_min <= f_max [Hz]")
        object.__setattr__(self, "band", (lo, hi))

    @property
    def whole_axis(self) -> tuple[bool, bool]:
        """(reaches f = 0, reaches f = inf): whether the band is open at each end."""
        return self.band[0] == 0.0, self.band[1] == math.inf

    @property
    def omega(self) -> np.ndarray:
        """Nodes as angular frequency [rad/s]."""
        return 2.0 * np.pi * self.freq_hz

    @functools.cached_property
    def log_omega(self) -> np.ndarray:
        """ln(omega) of the nodes, sorted [ln(rad/s)] (for the local node spacing)."""
        return np.log(np.sort(self.omega))

    @property
    def peak_tolerance(self) -> float:
        """Relative error [-] a resonance peak may add on this rule: the package's 1e-12
        (:data:`~suspopt.spectra.peaks.PEAK_TOLERANCE`) on a finite band, 1e-6 on the
        whole axis (:data:`~suspopt.spectra.peaks.WHOLE_AXIS_TOLERANCE`)."""
        return WHOLE_AXIS_TOLERANCE if any(self.whole_axis) else PEAK_TOLERANCE

    @functools.cached_property
    def peak_half_widths(self) -> np.ndarray:
        """Per interval of :attr:`log_omega`, the least half-width asin(zeta) [ln(rad/s)]
        of a resonance peak over it that the rule integrates to :attr:`peak_tolerance`
        (:func:`~suspopt.spectra.peaks.resolvable_half_widths`)."""
        return resolvable_half_widths(self.log_omega, self.peak_tolerance)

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
        f_min, f_max = _check_band(f_min, f_max)
        check_positive("df", df, " [Hz]")
        n = (f_max - f_min) / df + 1e-9
        if n > MAX_NODES:
            raise SuspoptError(f"df = {df!r} Hz over {f_min:g}-{f_max:g} Hz gives {n:.3g} "
                               f"nodes, more than {MAX_NODES}; give a larger df [Hz]")
        n = int(np.floor(n)) + 1
        f = f_min + df * np.arange(n)
        w = np.full(n, 2.0 * np.pi * df)
        return cls(f, w, name=f"uniform {f_min:g}:{df:g}:{f_max:g} Hz (Riemann)",
                   band=(f_min, f_max))

    @classmethod
    def gauss_log(cls, f_min: float = 0.1, f_max: float = 50.0, panels: int = 40,
                  nodes_per_panel: int = 12) -> FrequencyGrid:
        """Gauss-Legendre rule on panels equally spaced in log frequency.

        integral S(omega) d omega = integral S(e^u) e^u du, u = ln omega, with
        ``nodes_per_panel`` Gauss-Legendre nodes on each of ``panels`` equal
        panels of u over [ln omega_min, ln omega_max].
        """
        f_min, f_max = _check_band(f_min, f_max)
        panels, nodes_per_panel = _count("panels", panels), _count("nodes_per_panel",
                                                                   nodes_per_panel)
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
                        f"{f_min:g}-{f_max:g} Hz", band=(f_min, f_max))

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
        nodes_per_panel = _count("nodes_per_panel", nodes_per_panel)
        if int(k.sum()) * nodes_per_panel > MAX_NODES:
            raise SuspoptError(f"panels x nodes_per_panel = {int(k.sum()) * nodes_per_panel} "
                               f"nodes, more than {MAX_NODES}; give fewer")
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
        return cls(omega / (2 * np.pi), wu * omega, name=name, band=(float(e[0]), float(e[-1])))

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

        The whole axis: ``f_min = 0`` and/or ``f_max = math.inf`` keep the
        graded rule over 0.1-50 Hz (or the finite end given) and add each open
        tail mapped by omega = omega_edge e^(+-u), Gauss-Legendre with 16 nodes
        on each panel of :data:`TAIL_PANELS` in u, out to :data:`TAIL_LIMITS`
        (1e-30 and 1e30 rad/s; 144 nodes a tail).  On a power-law road the
        tail integrands of acceleration, travel and tyre force decay like
        e^(-a u); the rule is within 1e-6 of adaptive quadrature over the
        whole axis for 1 < w < 5 (tests/test_band_whole_axis.py).  Outputs whose
        integral diverges at an open end (displacements at f -> 0, tyre force
        with tyre damping at f -> inf for w <= 3, ...) are refused by
        :func:`~suspopt.spectra.kernel.mean_square`.
        """
        f_min, f_max = _check_band(f_min, f_max, allow_whole_axis=True)
        lo = f_min if f_min > 0 else min(DEFAULT_BAND[0], 0.5 * f_max)
        hi = f_max if f_max < math.inf else max(DEFAULT_BAND[1], 2.0 * lo)
        core = cls._graded_default(lo, hi)
        if (lo, hi) == (f_min, f_max):
            return core
        omega, weights = [core.omega], [core.weights]
        if f_min == 0:
            o, w = _tail(2 * np.pi * lo, False, TAIL_LIMITS[0])
            omega.insert(0, o[::-1])
            weights.insert(0, w[::-1])
        if f_max == math.inf:
            o, w = _tail(2 * np.pi * hi, True, TAIL_LIMITS[1])
            omega.append(o)
            weights.append(w)
        omega, weights = np.concatenate(omega), np.concatenate(weights)
        return cls(omega / (2 * np.pi), weights, band=(f_min, f_max),
                   name=f"default: {core.name.removeprefix('default: ')} + Gauss-Legendre on "
                        f"the mapped tail(s) to {f_min:g}-{f_max:g} Hz "
                        f"({omega.size} nodes)")

    @classmethod
    def _graded_default(cls, f_min: float, f_max: float) -> FrequencyGrid:
        """The default rule's graded panels over a finite band [f_min, f_max] [Hz]."""
        edges, panels = default_panels(f_min, f_max)
        if panels.sum() * DEFAULT_NODES_PER_PANEL > MAX_NODES:
            raise SuspoptError(f"the band {f_min:g}-{f_max:g} Hz needs {int(panels.sum())} "
                               f"panels, more than the rule allows; give a narrower band")
        return cls.graded(edges, panels, DEFAULT_NODES_PER_PANEL,
                          name=f"default: Gauss-Legendre {int(panels.sum())}x"
                               f"{DEFAULT_NODES_PER_PANEL} graded log panels "
                               f"{f_min:g}-{f_max:g} Hz")


def _count(name, value) -> int:
    """A whole count >= 1 (panels, nodes)."""
    whole = isinstance(value, int | np.integer) or (
        isinstance(value, float | np.floating) and float(value).is_integer())
    if isinstance(value, bool) or not whole or value < 1:
        raise SuspoptError(f"{name} = {value!r} must be a whole number >= 1")
    if value > MAX_NODES:
        raise SuspoptError(f"{name} = {value!r} is more than {MAX_NODES}")
    return int(value)


#: Most nodes a rule may have (a mean square costs one pass per node and design).
MAX_NODES = 1_000_000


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


def check_grid(grid) -> FrequencyGrid:
    """``grid`` if it is a FrequencyGrid, the cached default for None, else SuspoptError."""
    if grid is None:
        return default_grid()
    if not isinstance(grid, FrequencyGrid):
        raise SuspoptError(f"grid must be a FrequencyGrid or None, got {type(grid).__name__}")
    return grid


#: Panel growth away from a refined resonance: panels [d, 4 d] from the peak (GL-16: ~1e-15).
RESONANCE_GRADING = 4.0


def graded_cuts(u_n: float, zeta: float, width: float, floor: float) -> np.ndarray:
    """Panel edges in u = ln omega around a resonance at u_n of damping ratio ``zeta``.

    A central panel [u_n - z, u_n + z] (z = max(zeta, ``floor``)) and panels growing
    by :data:`RESONANCE_GRADING` away from it until they span ``width`` (the band's
    width in u): a panel at distance d from a pole zeta off the axis integrates to
    ~1e-15 with 16 Gauss-Legendre nodes (the Bernstein-ellipse bound).
    """
    z = max(float(zeta), floor)
    steps = z * RESONANCE_GRADING ** np.arange(
        math.ceil(math.log(max(width, z) / z, RESONANCE_GRADING)) + 1)
    return u_n + np.concatenate([-steps, steps])


@functools.cache
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """numpy's Gauss-Legendre nodes and weights of ``n`` points (read-only, computed once:
    each call solves an eigenvalue problem, ~0.1 ms, once per refined rule before)."""
    x, w = np.polynomial.legendre.leggauss(n)
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


def rule_on_cuts(cuts, band, name: str, bucket: int | None = None) -> FrequencyGrid:
    """Gauss-Legendre (16 nodes a panel) on the panels between the sorted unique ``cuts``
    in u = ln omega [ln(rad/s)] (clipped to ``band`` [Hz]), padded with zero-weight
    nodes to a power of two (>= 256; few compiled shapes), or with ``bucket`` to a
    multiple of it (a rule compiled once, as a sweep's); ``name`` + the node count."""
    lo, hi = np.log(2 * np.pi * np.asarray(band, dtype=float))
    u = np.unique(np.clip(np.concatenate([np.ravel(c) for c in cuts]), lo, hi))
    x, wx = _gauss_legendre(16)
    half, mid = 0.5 * np.diff(u)[:, None], 0.5 * (u[1:] + u[:-1])[:, None]
    omega = np.exp((mid + half * x[None, :]).ravel())
    weights = (half * wx[None, :]).ravel() * omega
    pad = ((1 << max(8, (omega.size - 1).bit_length())) - omega.size if bucket is None
           else -omega.size % bucket)
    omega = np.concatenate([omega, np.full(pad, omega[0])])
    weights = np.concatenate([weights, np.zeros(pad)])
    return FrequencyGrid(omega / (2 * np.pi), weights, band=tuple(band),
                         name=f"{name} ({omega.size} nodes)")


@functools.lru_cache(maxsize=1024)
def resonance_rule(band: tuple, name: str, modes: tuple, floor: float) -> FrequencyGrid:
    """Gauss-Legendre (16 nodes a panel, :func:`rule_on_cuts`) over ``band`` [Hz] on panels
    at most 0.5 wide in u = ln omega, graded at each resonance of ``modes`` ((omega_n
    [rad/s], zeta [-]), ...; :func:`graded_cuts` with ``floor``); named ``name``, "refined
    at the resonances".  Cached (immutable rules): a sweep re-integrates a flagged design
    once per weighting on the same rule."""
    lo, hi = np.log(2 * np.pi * np.array(band))
    cuts = [np.linspace(lo, hi, max(2, math.ceil((hi - lo) / 0.5) + 1))]
    cuts += [graded_cuts(np.log(omega_n), zeta, hi - lo, floor) for omega_n, zeta in modes]
    return rule_on_cuts(cuts, band, f"{name}, refined at the resonances")


def default_panels(f_min: float, f_max: float) -> tuple[np.ndarray, np.ndarray]:
    """(zone edges [Hz], panels per zone) of the default rule's graded panels over
    [f_min, f_max] [Hz] (:data:`DEFAULT_ZONES`: each zone's panel density, at least one
    panel per zone piece); the panels of :meth:`FrequencyGrid.default` and of the half
    car's rule."""
    z_edges = np.array([e for e, _ in DEFAULT_ZONES] + [DEFAULT_ZONES_END])
    density = np.array([k for _, k in DEFAULT_ZONES]) / np.diff(np.log(z_edges))
    inner = z_edges[1:-1]
    edges = np.concatenate([[f_min], inner[(inner > f_min) & (inner < f_max)], [f_max]])
    zone = np.clip(np.searchsorted(z_edges, 0.5 * (edges[1:] + edges[:-1])) - 1, 0,
                   len(DEFAULT_ZONES) - 1)
    panels = np.maximum(1, np.ceil(density[zone] * np.diff(np.log(edges)) - 1e-6))
    return edges, panels.astype(int)


# --------------------------------------------------------------------------- delayed inputs
#: Most radians of omega tau one Gauss-Legendre panel of :func:`delay_rule` spans (GL-16
#: integrates e^{j kappa x} on [-1, 1] to ~1e-15 for kappa <= 4; Davis & Rabinowitz,
#: *Methods of Numerical Integration*, 2nd ed., 1984, sec. 2.7).
PHASE_PER_PANEL = 8.0

#: :func:`delay_rule` pads its nodes (zero weights) to a multiple of this (few compiled shapes).
NODE_BUCKET = 64


@functools.lru_cache(maxsize=256)
def default_log_cuts(f_min: float, f_max: float) -> np.ndarray:
    """Edges in ln omega of the default rule's graded panels over [f_min, f_max] [Hz]
    (:func:`default_panels`, as :meth:`FrequencyGrid.default`); cached, read-only."""
    edges, panels = default_panels(f_min, f_max)
    lo = np.log(2 * np.pi * edges)
    return _read_only(np.concatenate([np.linspace(lo[i], lo[i + 1], panels[i] + 1)[:-1]
                                      for i in range(panels.size)] + [lo[-1:]]))


def _read_only(x: np.ndarray) -> np.ndarray:
    x.setflags(write=False)
    return x


def phase_pieces(tau: float, u: np.ndarray) -> list[int]:
    """Pieces of each panel (edges ``u`` in ln omega) so that none spans more than
    :data:`PHASE_PER_PANEL` rad of omega ``tau`` [s]."""
    return [max(1, math.ceil(tau * (math.exp(u1) - math.exp(u0)) / PHASE_PER_PANEL - 1e-9))
            for u0, u1 in zip(u[:-1], u[1:], strict=True)]


@functools.lru_cache(maxsize=256)
def delay_rule_size(tau: float, f_min: float = 0.1, f_max: float = 50.0) -> int:
    """Nodes of :func:`delay_rule` for the longest delay ``tau`` [s] over [f_min, f_max]
    [Hz], before padding: 16 a piece, about 2 tau (omega_max - omega_min) for long
    delays.  Computed without building the rule (the work budget)."""
    return DEFAULT_NODES_PER_PANEL * sum(phase_pieces(tau, default_log_cuts(f_min, f_max)))


def max_delay(f_min: float, f_max: float) -> float:
    """The longest delay [s] whose :func:`delay_rule` over [f_min, f_max] [Hz] stays within
    :data:`MAX_NODES` (1 % margin for :func:`round_delay_up`)."""
    u = default_log_cuts(f_min, f_max)
    span = 2 * math.pi * (f_max - f_min)
    # pieces <= tau span / PHASE_PER_PANEL + panels
    return max(MAX_NODES / DEFAULT_NODES_PER_PANEL - (u.size - 1), 1.0) \
        * PHASE_PER_PANEL / span / 1.01


def round_delay_up(tau: float) -> float:
    """``tau`` [s] rounded up to 3 significant digits (0 stays 0): nearby speeds share one
    cached rule, and a rule cut for the longer delay is as fine or finer (1.0035 s ->
    1.01 s, never down to 1 s)."""
    if tau <= 0:
        return 0.0
    scale = 10.0 ** (2 - math.floor(math.log10(tau)))
    up = math.ceil(tau * scale)
    return up / scale if up / scale >= tau else (up + 1) / scale


@functools.lru_cache(maxsize=256)
def delay_cuts(tau: float, f_min: float = 0.1, f_max: float = 50.0) -> np.ndarray:
    """Panel edges in ln omega of :func:`delay_rule`: the default rule's graded panels, each
    cut into :func:`phase_pieces` equal pieces in omega (cached, read-only: every call of
    the default rule reads them)."""
    cuts = []
    u = default_log_cuts(f_min, f_max)
    for u0, u1, n in zip(u[:-1], u[1:], phase_pieces(tau, u), strict=True):
        w0, w1 = math.exp(u0), math.exp(u1)
        cuts.append(np.log(np.linspace(w0, w1, n + 1))[:-1])
    return _read_only(np.concatenate(cuts + [u[-1:]]))


@functools.lru_cache(maxsize=64)
def delay_rule(tau: float, f_min: float = 0.1, f_max: float = 50.0,
               label: str = "default") -> FrequencyGrid:
    """The default rule for inputs delayed by up to ``tau`` [s] over [f_min, f_max] [Hz].

    The default rule's graded log panels (:func:`default_log_cuts`), each cut into equal
    pieces in omega so that none spans more than :data:`PHASE_PER_PANEL` rad of
    omega tau; Gauss-Legendre with 16 nodes a piece, padded with zero-weight nodes to a
    multiple of :data:`NODE_BUCKET`.  With ``tau`` = 0 it has the default rule's panels.
    The half car's rule (:func:`suspopt.spectra.polynomial.delay_grid`, its accuracy
    measured there) and any LinearModel's (:func:`suspopt.spectra.modal.default_rule`).
    Cached per (tau, band, label); give ``tau`` through :func:`round_delay_up`.
    """
    cuts = delay_cuts(tau, f_min, f_max)
    x, wx = np.polynomial.legendre.leggauss(DEFAULT_NODES_PER_PANEL)
    half = 0.5 * np.diff(cuts)[:, None]
    mid = 0.5 * (cuts[1:] + cuts[:-1])[:, None]
    omega = np.exp((mid + half * x[None, :]).ravel())
    weights = (half * wx[None, :]).ravel() * omega
    n_panels = cuts.size - 1
    pad = -omega.size % NODE_BUCKET
    omega = np.concatenate([omega, np.full(pad, omega[0])])
    weights = np.concatenate([weights, np.zeros(pad)])
    return FrequencyGrid(omega / (2 * np.pi), weights, band=(f_min, f_max),
                         name=f"{label}: Gauss-Legendre {n_panels}x"
                              f"{DEFAULT_NODES_PER_PANEL} graded log panels, <= "
                              f"{PHASE_PER_PANEL:g} rad of delay phase each, tau = {tau:.4g} s, "
                              f"{f_min:g}-{f_max:g} Hz ({omega.size} nodes)")
