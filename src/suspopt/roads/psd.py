"""Road-profile spectra: power-law roads and the ISO 8608 classes.

The reference report (its Listing 2, l. 23; compendium Eq. 5.29) uses the
temporal road-displacement PSD at speed v [m/s]::

    G_zr(omega) = v^(w - 1) * Phi * omega^(-w)           [m^2 / (rad/s)]

which is the spatial PSD Phi(Omega) = Phi * Omega^(-w) [m^2 / (rad/m)] over the
angular spatial frequency Omega = omega / v [rad/m], divided by v.  Both are
one-sided: the profile variance is the integral over (0, inf).

ISO 8608:2016 states a class by the geometric mean G_d(n0) of its band of
displacement PSD at n0 = 0.1 cycle/m, with G_d(n) = G_d(n0) (n / n0)^(-w),
w = 2, n [cycle/m], G_d [m^2/(cycle/m)] = [m^3].  Since Omega = 2 pi n and the
variance in a band is the same in either variable (Phi dOmega = G_d dn)::

    Phi(Omega) = G_d(Omega / 2 pi) / (2 pi)
    => severity Phi = G_d(n0) * (2 pi n0)^w / (2 pi),  waviness = w.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from .._jax import is_tracer, jax, jnp, x64
from ..errors import SuspoptError, check_positive, describe, shorten
from ..models.vehicle import check_range, frozen_param
from .coherence import DEFAULT_COHERENCE, check_coherence

__all__ = ["PowerLawRoad", "TabulatedRoad", "iso8608_road", "ISO8608_CLASSES", "ISO8608_N0",
           "SEVERITY_RANGE", "WAVINESS_RANGE", "TABLE_FREQUENCY_RANGE", "TABLE_PSD_RANGE",
           "TABLE_END_SLOPE", "TABLE_MAX_SLOPE", "TABLE_MIN_SPACING", "check_road"]

#: Admissible severity Phi = Phi(Omega = 1 rad/m) [m^2/(rad/m)].  ISO 8608's roughest
#: class H has 0.0165 (w = 2) and the reference study's roads 1e-6 ... 1e-4; 1e-12 is a
#: surface smoother than polished steel (micrometre profile), 1 is 60 x class H.
SEVERITY_RANGE = (1e-12, 1.0)
#: Admissible waviness w [-] (0 excluded).  Measured roads have 1.5 <= w <= 3.5 (ISO 8608
#: takes 2; Andren 2006); beyond 6 the factor v^(w-1) and omega^-w span more decades than
#: a spectrum of a road can mean (at w >= 30 the solvers overflow).
WAVINESS_RANGE = (0.0, 6.0)


#: Admissible tabulated spatial frequency n [cycle/m]: wavelengths from 100 km to 1 mm.
#: ISO 8608:2016 (clause 5) classifies 0.011-2.83 cycle/m (wavelengths 90 m to 0.35 m) and
#: profilometers record about 0.01-10 cycle/m; a tyre's contact patch (about 0.1-0.2 m)
#: filters out everything shorter than a few millimetres.
TABLE_FREQUENCY_RANGE = (1e-5, 1e3)
#: Admissible tabulated displacement PSD G_d(n) [m^3].  ISO 8608's class means A-H at
#: n0 = 0.1 cycle/m span 16e-6 ... 0.26 m^3 (Table 1); extended as (n / n0)^-w over
#: TABLE_FREQUENCY_RANGE with 1.5 <= w <= 3.5 (measured roads) they stay inside
#: 1e-30 ... 1e6 m^3 (a polished surface at millimetre wavelengths to the roughest class
#: at 100 km).  Beyond it the squares and integrals of the spectrum leave float64's range
#: (1e300 overflows, 5e-324 underflows: issue 16, section 5.5).
TABLE_PSD_RANGE = (1e-30, 1e6)
#: Steepest end slope |d ln G_d / d ln n| [-] of a table: the power law it is extrapolated
#: with beyond its first and last points.  Twice the steepest waviness a PowerLawRoad
#: accepts (WAVINESS_RANGE: 6), room for a ripple at the ends of a measured table
#: (tests/test_trips_lagrangian.py's ripples reach 9); across the 8 decades of
#: TABLE_FREQUENCY_RANGE it changes G_d by at most 1e96, far inside float64, where an end
#: slope of 1e5 (two end points 1e-7 apart) overflowed the spectrum to inf.
TABLE_END_SLOPE = 2.0 * WAVINESS_RANGE[1]
#: Steepest slope |d ln G_d / d ln n| [-] between any two neighbouring points: G_d may
#: change e-fold within 0.1 % of frequency (a resolved peak of a periodic feature, such as
#: the joints of concrete slabs, has slopes of tens to hundreds).  Steeper is two points
#: typed almost on top of each other; the speed plans' bounds use the slopes as speed
#: exponents and lose their certificate beyond about 1e4 (measured: 3e4 gave a gap of nan).
TABLE_MAX_SLOPE = 1e3
#: Least relative spacing (n_k+1 - n_k) / n_k [-] of a table's frequencies: a 100 km record
#: resolves 1e-5 cycle/m, i.e. 1e-6 relative at 10 cycle/m; closer points are a typing
#: or rounding slip and make the end slopes meaningless.
TABLE_MIN_SPACING = 1e-7


def _check_table(n: np.ndarray, g: np.ndarray) -> None:
    """Refuse a table outside the plausible ranges, naming the first offending sample."""
    lo, hi = TABLE_FREQUENCY_RANGE
    bad = np.flatnonzero((n < lo) | (n > hi))
    if bad.size:
        k = int(bad[0])
        raise SuspoptError(f"road spatial_frequency[{k}] = {float(n[k])!r} cycle/m is outside "
                           f"the plausible range [{lo:g}, {hi:g}] cycle/m (wavelengths 100 km "
                           "to 1 mm)")
    lo, hi = TABLE_PSD_RANGE
    bad = np.flatnonzero((g < lo) | (g > hi))
    if bad.size:
        k = int(bad[0])
        raise SuspoptError(f"road psd_values[{k}] = {float(g[k])!r} m^3 (at spatial_frequency "
                           f"{float(n[k])!r} cycle/m) is outside the plausible range "
                           f"[{lo:g}, {hi:g}] m^3 of a road's displacement PSD (ISO 8608 "
                           "class means A-H: 1.6e-5 ... 0.26 m^3 at 0.1 cycle/m)")
    gap = np.diff(n) / n[:-1]
    bad = np.flatnonzero(gap < TABLE_MIN_SPACING)
    if bad.size:
        k = int(bad[0])
        raise SuspoptError(f"road spatial_frequency[{k}] = {float(n[k])!r} and [{k + 1}] = "
                           f"{float(n[k + 1])!r} cycle/m are closer than "
                           f"{TABLE_MIN_SPACING:g} relative; merge them or space them wider")
    ln, lg = np.log(n), np.log(g)
    slopes = np.diff(lg) / np.diff(ln)
    bad = np.flatnonzero(np.abs(slopes) > TABLE_MAX_SLOPE)
    if bad.size:
        k = int(bad[0])
        raise SuspoptError(
            f"road psd_values[{k}], [{k + 1}] = {float(g[k])!r}, {float(g[k + 1])!r} m^3 at "
            f"spatial_frequency {float(n[k])!r}, {float(n[k + 1])!r} cycle/m change with a "
            f"slope d ln G / d ln n = {float(slopes[k]):.4g}, steeper than "
            f"{TABLE_MAX_SLOPE:g}; check the table (two points typed almost on top of each "
            "other?)")
    for name, (i, j) in (("first", (0, 1)), ("last", (-2, -1))):
        slope = (lg[j] - lg[i]) / (ln[j] - ln[i])
        if abs(slope) > TABLE_END_SLOPE:
            k = n.size + i if i < 0 else i
            raise SuspoptError(
                f"road psd_values[{k}], [{k + 1}] = {float(g[i])!r}, {float(g[j])!r} m^3 at "
                f"spatial_frequency {float(n[i])!r}, {float(n[j])!r} cycle/m: the {name} "
                f"interval's slope d ln G / d ln n = {slope:.4g} is steeper than "
                f"{TABLE_END_SLOPE:g}; the table is extrapolated with it beyond its {name} "
                "point")


def _user(x):
    """A result a user reads: a numpy array, unless traced (inside jit/grad/vmap)."""
    return x if is_tracer(x) else np.asarray(x)

#: ISO 8608 reference spatial frequency n0 [cycle/m].
ISO8608_N0 = 0.1

#: ISO 8608 (Table 1/Annex) geometric-mean G_d(n0) per class [m^3] (= 1e-6 * 16 * 4^k).
ISO8608_CLASSES = {c: 16e-6 * 4.0**k for k, c in enumerate("ABCDEFGH")}


@dataclasses.dataclass(frozen=True)
class PowerLawRoad:
    """A road with spatial PSD Phi(Omega) = severity * Omega^(-waviness).

    Parameters
    ----------
    severity : float or array
        Phi [m^2/(rad/m) at Omega = 1 rad/m, i.e. m^(2-w) rad^(w-1)]; inside
        :data:`SEVERITY_RANGE` (1e-12 ... 1).
    waviness : float or array
        w [-]; 0 < w <= 6 (:data:`WAVINESS_RANGE`; ISO 8608 uses 2).
    coherence : "isotropic", float or callable
        gamma(n) between the left and right tracks (:mod:`suspopt.roads.coherence`):
        "isotropic" (default, Kamash & Robson 1978), a number in [0, 1], or gamma(n, B).
        Only two-track models (the full car) read it; static (not a pytree leaf).

    Notes
    -----
    The temporal PSD at speed v is ``psd(omega, v) = v^(w-1) Phi omega^(-w)``
    (compendium Eq. 5.29, the report's Listing 2).  Because of that factor the
    mean square of any linear response is exactly v^(w-1) times its value at
    1 m/s (:attr:`speed_exponent`).
    """

    severity: Any
    waviness: Any
    coherence: Any = DEFAULT_COHERENCE

    def __post_init__(self):
        object.__setattr__(self, "coherence", check_coherence(self.coherence, "road coherence"))
        for name in ("severity", "waviness"):
            v = getattr(self, name)
            if is_tracer(v) or isinstance(v, jax.Array):
                continue
            check_positive(f"road {name}", v)
            lo, hi = SEVERITY_RANGE if name == "severity" else WAVINESS_RANGE
            check_range(f"road {name}", v, lo, hi,
                        "m^2/(rad/m) at 1 rad/m" if name == "severity" else "")
            object.__setattr__(self, name, frozen_param(v))  # no longer the caller's array

    #: Power-law roads admit the exact speed scaling of the mean square.
    is_power_law = True

    @property
    def speed_exponent(self):
        """Exponent e with mean square(v) = v^e * mean square(1 m/s): e = w - 1."""
        return self.waviness - 1.0

    @x64
    def spatial_psd(self, wavenumber):
        """Spatial PSD Phi(Omega) = Phi Omega^(-w) [m^2/(rad/m)], Omega [rad/m]."""
        return _user(self.severity * jnp.asarray(wavenumber) ** (-self.waviness))

    @x64
    def psd(self, omega, speed):
        """Temporal PSD G_zr(omega) = v^(w-1) Phi omega^(-w) [m^2/(rad/s)].

        Parameters
        ----------
        omega : array_like
            Angular frequency [rad/s], > 0.
        speed : float or array_like
            Vehicle speed v [m/s], > 0 (broadcasts with ``omega``).
        """
        w = self.waviness
        return _user(jnp.asarray(speed) ** (w - 1.0) * self.severity * jnp.asarray(omega) ** (-w))

    def variance(self, n_min: float, n_max: float) -> float:
        """Profile variance in the spatial band [n_min, n_max] [cycle/m] → [m^2].

        Closed form of the integral of Phi Omega^(-w) dOmega over [2 pi n_min, 2 pi n_max].
        """
        check_positive("n_min", n_min, " [cycle/m]")
        check_positive("n_max", n_max, " [cycle/m]")
        w, phi = float(self.waviness), float(self.severity)
        lo, hi = 2 * math.pi * n_min, 2 * math.pi * n_max
        if abs(w - 1.0) < 1e-12:
            return phi * math.log(hi / lo)
        return phi * (lo ** (1 - w) - hi ** (1 - w)) / (w - 1)

    def describe(self) -> str:
        """Short human-readable description."""
        return f"power-law road (severity {float(self.severity):.4g}, waviness " \
               f"{float(self.waviness):.4g})"


def _flatten_power_law(road):
    return (road.severity, road.waviness), road.coherence


def _unflatten_power_law(coherence, children):
    obj = object.__new__(PowerLawRoad)  # no validation: leaves may be tracers
    object.__setattr__(obj, "severity", children[0])
    object.__setattr__(obj, "waviness", children[1])
    object.__setattr__(obj, "coherence", coherence)
    return obj


jax.tree_util.register_pytree_node(PowerLawRoad, _flatten_power_law, _unflatten_power_law)


@dataclasses.dataclass(frozen=True)
class TabulatedRoad:
    """A measured road: spatial displacement PSD tabulated against spatial frequency.

    Parameters
    ----------
    spatial_frequency : array_like
        n_k [cycle/m], strictly increasing, > 0 (at least two values).
    psd_values : array_like
        G_d(n_k) [m^2/(cycle/m)] = [m^3], > 0: the one-sided displacement PSD
        per cycle/m, as ISO 8608 and most profilometers state it.
    name : str, optional
        Label for tables and files.
    coherence : "isotropic", float or callable
        Between the left and right tracks, as :class:`PowerLawRoad`'s ("isotropic" uses
        the table's local slope: :func:`suspopt.roads.coherence.local_waviness`).

    Notes
    -----
    Between the tabulated points G_d is interpolated linearly in
    (ln n, ln G_d), i.e. as a power law on each interval; outside
    [n_0, n_last] it is extrapolated with the power law of the first or last
    interval (the end slopes).  A table sampled from a power law therefore
    reproduces it exactly everywhere.

    Units (module docstring): with Omega = 2 pi n [rad/m] the PSD per rad/m is
    Phi(Omega) = G_d(Omega / 2 pi) / (2 pi), and at speed v the temporal PSD
    is G_zr(omega) = Phi(omega / v) / v [m^2/(rad/s)] (compendium Eq. 5.29).
    The mean square of a response does not scale with a single power of v
    (``is_power_law = False``): a sweep evaluates every speed in full.
    """

    spatial_frequency: Any
    psd_values: Any
    name: str = "tabulated"
    coherence: Any = DEFAULT_COHERENCE

    def __post_init__(self):
        object.__setattr__(self, "coherence", check_coherence(self.coherence, "road coherence"))
        n, g = self.spatial_frequency, self.psd_values
        if is_tracer(n) or is_tracer(g) or isinstance(n, jax.Array) or isinstance(g, jax.Array):
            return
        n = np.asarray(n, dtype=np.float64)
        g = np.asarray(g, dtype=np.float64)
        if n.ndim != 1 or n.shape != g.shape or n.size < 2:
            raise SuspoptError(f"TabulatedRoad needs 1-D spatial_frequency and psd_values of one "
                               f"length >= 2, got shapes {n.shape} and {g.shape}")
        check_positive("road spatial_frequency", n, " [cycle/m]")
        check_positive("road psd_values", g, " [m^3]")
        if np.any(np.diff(n) <= 0):
            raise SuspoptError("road spatial_frequency must be strictly increasing [cycle/m]")
        _check_table(n, g)
        object.__setattr__(self, "spatial_frequency", frozen_param(n))
        object.__setattr__(self, "psd_values", frozen_param(g))

    #: The speed scaling of power-law roads does not hold: evaluate every speed.
    is_power_law = False

    #: One table is one road (its leaves are the table, not a batch).
    batch_shape = ()

    @classmethod
    @x64
    def sample(cls, road, spatial_frequency, name: str = "tabulated") -> TabulatedRoad:
        """Tabulate another road's spatial PSD at ``spatial_frequency`` [cycle/m].

        G_d(n) = 2 pi Phi(2 pi n), with Phi the road's ``spatial_psd`` [m^2/(rad/m)].
        """
        n = np.asarray(spatial_frequency, dtype=np.float64)
        check_positive("spatial_frequency", n, " [cycle/m]")
        g = 2 * np.pi * np.asarray(road.spatial_psd(2 * np.pi * n), dtype=np.float64)
        return cls(n, g, name=name)

    def _log_psd(self, n):
        # ravel: batch code may append singleton axes to every road leaf; a table is 1-D
        lx = jnp.log(jnp.ravel(jnp.asarray(self.spatial_frequency)))
        ly = jnp.log(jnp.ravel(jnp.asarray(self.psd_values)))
        x = jnp.log(n)
        y = jnp.interp(x, lx, ly)
        lo = ly[0] + (ly[1] - ly[0]) / (lx[1] - lx[0]) * (x - lx[0])
        hi = ly[-1] + (ly[-1] - ly[-2]) / (lx[-1] - lx[-2]) * (x - lx[-1])
        return jnp.where(x < lx[0], lo, jnp.where(x > lx[-1], hi, y))

    @x64
    def displacement_psd(self, n):
        """G_d(n) [m^3] at spatial frequency n [cycle/m] (log-log interpolated)."""
        return _user(jnp.exp(self._log_psd(jnp.asarray(n, dtype=jnp.float64))))

    @x64
    def spatial_psd(self, wavenumber):
        """Phi(Omega) = G_d(Omega / 2 pi) / (2 pi) [m^2/(rad/m)], Omega [rad/m]."""
        omega_s = jnp.asarray(wavenumber, dtype=jnp.float64)
        return _user(self.displacement_psd(omega_s / (2 * jnp.pi)) / (2 * jnp.pi))

    @x64
    def psd(self, omega, speed):
        """Temporal PSD G_zr(omega) = Phi(omega / v) / v [m^2/(rad/s)].

        Parameters
        ----------
        omega : array_like
            Angular frequency [rad/s], > 0.
        speed : float or array_like
            Vehicle speed v [m/s], > 0 (broadcasts with ``omega``).
        """
        v = jnp.asarray(speed, dtype=jnp.float64)
        return _user(self.spatial_psd(jnp.asarray(omega, dtype=jnp.float64) / v) / v)

    def to_dict(self) -> dict:
        """``{"spatial_frequency": [...], "psd_values": [...]}`` ([cycle/m], [m^3]) for files."""
        return {"spatial_frequency": np.asarray(self.spatial_frequency).tolist(),
                "psd_values": np.asarray(self.psd_values).tolist()}

    @classmethod
    def from_dict(cls, data, name: str = "tabulated") -> TabulatedRoad:
        """Inverse of :meth:`to_dict` (keys ``spatial_frequency`` and ``psd_values``)."""
        if not isinstance(data, dict) or set(data) != {"spatial_frequency", "psd_values"}:
            raise SuspoptError(f"a tabulated road needs exactly the keys spatial_frequency "
                               f"[cycle/m] and psd_values [m^3], got {data!r}")
        return cls(data["spatial_frequency"], data["psd_values"], name=name)

    def describe(self) -> str:
        """Short human-readable description."""
        n = np.asarray(self.spatial_frequency)
        return f"tabulated road {self.name!r} ({n.size} points, {n[0]:.4g}-{n[-1]:.4g} cycle/m)"


def _flatten_tabulated(road):
    return (road.spatial_frequency, road.psd_values), (road.name, road.coherence)


def _unflatten_tabulated(aux, children):
    obj = object.__new__(TabulatedRoad)  # no validation: leaves may be tracers
    object.__setattr__(obj, "spatial_frequency", children[0])
    object.__setattr__(obj, "psd_values", children[1])
    object.__setattr__(obj, "name", aux[0])
    object.__setattr__(obj, "coherence", aux[1])
    return obj


jax.tree_util.register_pytree_node(TabulatedRoad, _flatten_tabulated, _unflatten_tabulated)


def iso8608_road(road_class: str) -> PowerLawRoad:
    """ISO 8608 road class "A" … "H" as a :class:`PowerLawRoad` (geometric mean of the class).

    severity = G_d(n0) (2 pi n0)^w / (2 pi), waviness w = 2, n0 = 0.1 cycle/m
    (ISO 8608:2016, Clause 5 and Table 1; conversion in the module docstring).

    Parameters
    ----------
    road_class : str
        "A" (very good) … "H" (very poor).

    Returns
    -------
    PowerLawRoad
    """
    key = str(road_class).strip().upper()
    if key not in ISO8608_CLASSES:
        raise SuspoptError(f"ISO 8608 road class {road_class!r} is not known; allowed: "
                           f"{', '.join(ISO8608_CLASSES)}")
    w = 2.0
    severity = ISO8608_CLASSES[key] * (2 * math.pi * ISO8608_N0) ** w / (2 * math.pi)
    return PowerLawRoad(severity=severity, waviness=w)


#: Frequencies [Hz] and speed [m/s] at which :func:`check_road` probes a road it did not
#: build: the report's band 0.1-50 Hz at 10 m/s.
PROBE_FREQUENCIES_HZ = (0.1, 1.0, 10.0, 50.0)
PROBE_SPEED = 10.0


def _probe_failure(name: str, road, what: str) -> SuspoptError:
    return SuspoptError(f"{name} = {describe(road)} is not a usable road: {what}; a road's "
                        "psd(omega [rad/s], speed [m/s]) must return one finite real value "
                        ">= 0 [m^2/(rad/s)] per frequency")


def _not_traceable(road) -> str:
    """Why jax.jit cannot take ``road`` as an argument ("" when it can)."""
    leaves = jax.tree_util.tree_leaves(road)
    if len(leaves) == 1 and leaves[0] is road:
        return (f"a {type(road).__name__} is not a JAX pytree, and this function evaluates "
                "psd inside jax.jit; register the class as a pytree whose leaves are its "
                "numbers (jax.tree_util.register_pytree_node_class), or tabulate it "
                "(TabulatedRoad.sample); sweep evaluates such a road as it is")
    for leaf in leaves:
        if not (isinstance(leaf, jax.Array) or is_tracer(leaf)):
            try:
                kind = np.asarray(leaf).dtype.kind
            except Exception:  # noqa: BLE001 - any leaf numpy cannot read
                kind = "O"
            if kind not in "biuf":
                return (f"its pytree leaf {shorten(repr(leaf), 40)} is not a number, and this "
                        "function evaluates psd inside jax.jit")
    return ""


@x64
def check_road(road, name: str = "road", eager: bool = False):
    """``road`` if it is a road whose spectrum is usable, else :class:`SuspoptError`.

    A road is an object with a ``psd(omega, speed)`` method (temporal PSD
    [m^2/(rad/s)] at angular frequency omega [rad/s] and speed v [m/s]).  The
    package's own roads (:class:`PowerLawRoad`, :class:`TabulatedRoad`) are
    validated when built; any other object's ``psd`` is called once on a small
    grid (:data:`PROBE_FREQUENCIES_HZ` at :data:`PROBE_SPEED`) and must return a
    real, finite, non-negative array with one value per frequency (its last
    axis), or the call is refused here naming the object and what is wrong,
    before any kernel sees it.  Unless ``eager`` (a caller that evaluates psd
    outside jax.jit, as the sweep does), the road must also be a JAX pytree of
    numbers, which the jitted kernels take as an argument.  Inside a trace (a
    road whose leaves are tracers) nothing is called.

    Raises
    ------
    SuspoptError
        Naming ``name``, the object and what its ``psd`` did.
    """
    if not callable(getattr(road, "psd", None)):
        raise SuspoptError(f"{name} = {road!r} is not a road (it needs a psd(omega, speed) "
                           "method: PowerLawRoad, TabulatedRoad, iso8608_road(...))")
    if isinstance(road, PowerLawRoad | TabulatedRoad):
        return road
    if any(is_tracer(x) for x in jax.tree_util.tree_leaves(road)):
        return road
    why = "" if eager else _not_traceable(road)
    if why:
        raise _probe_failure(name, road, why)
    omega = 2.0 * np.pi * np.asarray(PROBE_FREQUENCIES_HZ)
    try:
        out = road.psd(jnp.asarray(omega), PROBE_SPEED)
        arr = np.asarray(out)
    except Exception as exc:  # noqa: BLE001 - any failure of the user's code is reported
        raise _probe_failure(name, road, f"its psd raised {type(exc).__name__}: "
                                         f"{shorten(exc)}") from None
    if not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)) \
            or arr.dtype == np.bool_:
        raise _probe_failure(name, road, f"its psd returned values of dtype {arr.dtype}, not "
                                         "real numbers")
    if arr.shape[-1:] != omega.shape:
        raise _probe_failure(name, road, f"its psd returned shape {arr.shape} for "
                                         f"{omega.size} frequencies")
    if not np.all(np.isfinite(arr)):
        raise _probe_failure(name, road, "its psd returned values that are not finite")
    if np.any(arr < 0):
        raise _probe_failure(name, road, f"its psd returned negative values (min "
                                         f"{float(arr.min())!r})")
    return road


_ROAD_KEYS = ("severity", "waviness", "iso8608", "spatial_frequency", "psd_values")


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def road_from_dict(spec, where: str = "road", name: str = "tabulated"):
    """A road from a file's ``road = {...}`` table.

    Accepted forms: ``{severity = PHI, waviness = W}`` (a :class:`PowerLawRoad`),
    ``{iso8608 = "A".."H"}`` (:func:`iso8608_road`), or a measured spectrum
    ``{spatial_frequency = [n_k ...], psd_values = [G_d(n_k) ...]}`` in [cycle/m] and
    [m^3] (a :class:`TabulatedRoad`, as :func:`road_to_dict` writes it); each may add
    ``coherence = "isotropic"`` or a number in [0, 1] (between the left and right tracks,
    :mod:`suspopt.roads.coherence`; default "isotropic"; read by two-track models only).

    Parameters
    ----------
    spec : mapping
        The parsed table.
    where : str
        Where the table sits in its file, for error messages.
    name : str
        Name of a tabulated road.

    Raises
    ------
    SuspoptError
        On a value that is not a number, an unknown or missing key.
    """
    from collections.abc import Mapping

    if not isinstance(spec, Mapping):
        raise SuspoptError(f"{where} must be a table like {{ severity = 1e-6, waviness = 3.0 }} "
                           f"or {{ iso8608 = \"B\" }}, got {spec!r}")
    if "coherence" in spec:
        coherence = check_coherence(spec["coherence"], f"{where}.coherence")
        rest = {k: v for k, v in spec.items() if k != "coherence"}
        return dataclasses.replace(road_from_dict(rest, where, name), coherence=coherence)
    keys = set(spec)
    if keys == {"iso8608"}:
        try:
            return iso8608_road(spec["iso8608"])
        except SuspoptError as exc:
            raise SuspoptError(f"{where}.iso8608: {exc}") from None
    if keys == {"severity", "waviness"}:
        for k in ("severity", "waviness"):
            if not _is_number(spec[k]):
                raise SuspoptError(f"{where}.{k} = {spec[k]!r} is not a number; it must be > 0")
            check_positive(f"{where}.{k}", spec[k])
        return PowerLawRoad(severity=float(spec["severity"]), waviness=float(spec["waviness"]))
    if keys == {"spatial_frequency", "psd_values"}:
        for k in ("spatial_frequency", "psd_values"):
            v = spec[k]
            if not isinstance(v, list) or not all(_is_number(x) for x in v):
                raise SuspoptError(f"{where}.{k} = {v!r} must be a list of numbers")
        try:
            return TabulatedRoad(spec["spatial_frequency"], spec["psd_values"], name=name)
        except SuspoptError as exc:
            raise SuspoptError(f"{where}: {exc}") from None
    unknown = sorted(keys - set(_ROAD_KEYS))
    if unknown:
        raise SuspoptError(f"{where}: unknown key {unknown[0]!r}; allowed: severity and "
                           "waviness, or iso8608, or spatial_frequency and psd_values")
    raise SuspoptError(f"{where} must give both severity and waviness, or only iso8608, or "
                       f"both spatial_frequency and psd_values; got keys {sorted(keys)}")


def road_to_dict(road) -> dict:
    """The file table of a road (inverse of :func:`road_from_dict`).

    ``{"severity", "waviness"}`` for a :class:`PowerLawRoad`, the road's own
    ``to_dict()`` otherwise (a :class:`TabulatedRoad`'s table [cycle/m], [m^3]).
    """
    coherence = getattr(road, "coherence", DEFAULT_COHERENCE)
    extra = {} if coherence == DEFAULT_COHERENCE else {"coherence": coherence}
    if callable(coherence):
        raise SuspoptError(f"road {road!r} has a callable coherence, which a file cannot hold; "
                           "give it 'isotropic' or a number in [0, 1] to write it")
    if isinstance(road, PowerLawRoad):
        return {"severity": float(road.severity), "waviness": float(road.waviness), **extra}
    if hasattr(road, "to_dict"):
        return {**road.to_dict(), **extra}
    raise SuspoptError(f"road {road!r} cannot be written to a file")
