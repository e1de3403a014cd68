"""Time domain: random road realisations and :func:`simulate`, every model's simulation.

Road realisations (:func:`road_profile`)
----------------------------------------
A profile of ``N = round(length / dx)`` samples x_n = n dx is the random-phase
sum of cosines on the discrete-Fourier grid Omega_k = k dOmega, dOmega =
2 pi / (N dx) [rad/m] (Shinozuka's spectral-representation method, evaluated
with one inverse real FFT)::

    z(x_n) = sum_k A_k cos(Omega_k x_n + phi_k),   A_k = sqrt(2 Phi(Omega_k) dOmega)

with phi_k independent and uniform on [0, 2 pi) and Phi the road's one-sided
spatial PSD [m^2/(rad/m)] (``road.spatial_psd``; compendium Eq. 5.29 for a
power-law road).  The band is k = 1 .. N/2, i.e. [2 pi / (N dx), pi / dx] rad/m,
optionally narrowed to ``band``; the DC bin (k = 0) is zero, so the profile has
zero mean.  At the Nyquist bin (k = N/2, N even) a cosine cannot have a free
phase; it gets amplitude sqrt(Phi dOmega) and a random sign, so that its
mean square is Phi dOmega too.  Hence, for every seed, the profile's
mean square is exactly ``sum_k Phi(Omega_k) dOmega`` (a Riemann sum of the
road's variance over the band) and its periodogram is exactly the road's PSD
on the grid.  The profile is periodic with period N dx.

``amplitudes="rayleigh"`` instead draws complex Gaussian Fourier coefficients
with E|A_k|^2 = 2 Phi dOmega: a realisation of a stationary Gaussian process,
whose mean square then fluctuates from seed to seed like a measured record's.


Simulation (:func:`simulate`)
-----------------------------
A model with its own exact simulation registers it (a fast path,
:func:`suspopt.models.linear.register_simulation`): the quarter car's
(:mod:`suspopt.models.quarter_car_timedomain`, first-order hold on the road) and the
half car's (:mod:`suspopt.models.half_car_timedomain`, the rear wheel delayed by L / v,
exact for any L / dx); any other :class:`~suspopt.models.linear.LinearModel` takes the
generic path (:mod:`suspopt.timedomain.linear`).  The road record is checked here
(:func:`~suspopt.timedomain.records.check_track`) and the memory budget with
:func:`check_simulation_budget`.
"""

from __future__ import annotations

import math

import numpy as np

from .._jax import x64
from ..budget import check_memory
from ..errors import SuspoptError, check_positive
from ..models import half_car_timedomain, quarter_car_timedomain  # noqa: F401 - registrations
from ..models.linear import LinearModel, simulation_of
from ..models.quarter_car_timedomain import discretise
from .linear import simulate_linear
from .records import MAX_ROAD_HEIGHT, check_track, simulation_bytes

__all__ = ["MAX_ROAD_HEIGHT", "road_profile", "simulate", "discretise", "profile_band",
           "check_track", "PROFILE_BYTES_PER_SAMPLE", "simulation_bytes",
           "check_simulation_budget"]

#: Peak memory of road_profile per profile sample [bytes] (tracemalloc measures 53 B for
#: "exact", 61 B for "rayleigh": x, z, the half spectrum and its temporaries); a profile
#: is sized with it before anything is allocated.
PROFILE_BYTES_PER_SAMPLE = 96


def _rng(seed):
    if isinstance(seed, np.random.Generator):
        return seed
    try:
        return np.random.default_rng(seed)
    except (TypeError, ValueError):
        raise SuspoptError(f"seed = {seed!r} is not allowed; give None, a whole number >= 0 "
                           "or a numpy Generator") from None


def profile_band(length: float, dx: float) -> tuple[float, float]:
    """Spatial band [2 pi / (N dx), pi / dx] [rad/m] of a profile from :func:`road_profile`."""
    check_positive("length", length, " [m]")
    check_positive("dx", dx, " [m]")
    steps = float(length) / float(dx)
    if not (math.isfinite(steps) and steps >= 0.5):
        raise SuspoptError(f"length / dx = {steps:.4g} steps is not allowed; a profile needs a "
                           "finite number >= 1 of steps")
    n = int(round(steps))
    return 2 * math.pi / (n * dx), math.pi / dx


@x64
def road_profile(road, length: float, dx: float, seed=None, band=None,
                 amplitudes: str = "exact"):
    """A random road profile whose spatial PSD is the road's (module docstring).

    Parameters
    ----------
    road : PowerLawRoad or any road with ``spatial_psd(Omega)``
        One road (scalar parameters): its one-sided spatial PSD Phi(Omega)
        [m^2/(rad/m)] over Omega [rad/m] (ISO 8608 classes via
        :func:`suspopt.iso8608_road`, a tabulated road, ...).
    length : float
        Profile length [m]; rounded to a whole number N = round(length/dx) of
        steps, N >= 8.  The profile is periodic with period N dx.
    dx : float
        Sample spacing [m], > 0.  At speed v the time step is dx / v.
    seed : None, int or numpy.random.Generator
        Source of the random phases (``numpy.random.default_rng(seed)``); the
        same seed gives the same profile.
    band : (float, float), optional
        Keep only the wavenumbers Omega_min <= Omega_k <= Omega_max [rad/m]
        (others are zero).  For a study at speed v over f_min..f_max [Hz] use
        ``(2 pi f_min / v, 2 pi f_max / v)``.  Default: the whole grid
        [2 pi / (N dx), pi / dx].
    amplitudes : {"exact", "rayleigh"}
        "exact": A_k = sqrt(2 Phi(Omega_k) dOmega) (the mean square of every
        realisation is the band's variance exactly); "rayleigh": Gaussian
        Fourier coefficients (a Gaussian process; the mean square fluctuates).

    Returns
    -------
    x : ndarray (N,)
        Distance along the road [m], x_n = n dx.
    z : ndarray (N,)
        Road height [m], zero mean.

    Raises
    ------
    ResourceLimitError
        If the profile's memory (about :data:`PROFILE_BYTES_PER_SAMPLE` x N
        bytes) exceeds the budget (:mod:`suspopt.budget`).
    """
    check_positive("length", length, " [m]")
    check_positive("dx", dx, " [m]")
    if amplitudes not in ("exact", "rayleigh"):
        raise SuspoptError(f"amplitudes = {amplitudes!r} is not known; allowed: exact, rayleigh")
    if not callable(getattr(road, "spatial_psd", None)):
        raise SuspoptError(f"road = {road!r} has no spatial_psd(Omega) method; give a "
                           "PowerLawRoad, an ISO 8608 road or a tabulated road")
    length, dx = float(length), float(dx)
    steps = length / dx  # may be inf (1e300 / 1e-300): sized before any int or array
    if steps < 7.5:
        raise SuspoptError(f"length / dx = {steps:.4g} steps is too few; at least 8 are "
                           f"required (length = {length!r} m, dx = {dx!r} m)")
    check_memory(PROFILE_BYTES_PER_SAMPLE * steps,
                 f"a road profile of {steps:.4g} samples (length {length:g} m / dx {dx:g} m)",
                 "shorten it or sample it more coarsely (a larger dx); a long road is a "
                 "profile repeated (it is periodic) or several profiles of other seeds")
    n = int(round(steps))
    rng = _rng(seed)
    d_omega = 2 * math.pi / (n * dx)
    k = np.arange(n // 2 + 1)
    wavenumber = k * d_omega
    keep = k >= 1
    if band is not None:
        try:
            lo, hi = (float(b) for b in band)
        except (TypeError, ValueError):
            raise SuspoptError(f"band = {band!r} must be two numbers (Omega_min, Omega_max) "
                               "[rad/m]") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
            raise SuspoptError(f"band = {band!r} is not allowed; it needs 0 <= Omega_min < "
                               "Omega_max, finite [rad/m]")
        tol = 1e-9 * d_omega
        keep &= (wavenumber >= lo - tol) & (wavenumber <= hi + tol)
        if not keep.any():
            raise SuspoptError(f"band = {band!r} rad/m holds no wavenumber of the grid "
                               f"{d_omega:.4g}:{d_omega:.4g}:{math.pi / dx:.4g} rad/m; widen it "
                               "or lengthen the profile")
    phi = np.zeros(k.size)
    psd = np.asarray(road.spatial_psd(wavenumber[keep]), dtype=np.float64)
    if psd.shape != (int(keep.sum()),):
        raise SuspoptError(f"road.spatial_psd returned shape {psd.shape} for "
                           f"{int(keep.sum())} wavenumbers; give one road (scalar parameters)")
    if not np.all(np.isfinite(psd)) or np.any(psd < 0):
        raise SuspoptError("road.spatial_psd returned negative or non-finite values on the "
                           f"band {wavenumber[keep][0]:.4g}-{wavenumber[keep][-1]:.4g} rad/m")
    phi[keep] = psd
    var = phi * d_omega  # variance per bin [m^2]
    coef = np.zeros(k.size, dtype=np.complex128)
    # irfft: z_n = (1/n) [X_0 + 2 sum_{0<k<n/2} Re(X_k e^{2 pi i k n/N}) + X_{N/2} (-1)^n]
    if amplitudes == "exact":
        phase = rng.uniform(0.0, 2 * math.pi, size=k.size)
        coef = 0.5 * n * np.sqrt(2.0 * var) * np.exp(1j * phase)
        if n % 2 == 0:
            coef[-1] = n * np.sqrt(var[-1]) * rng.choice([-1.0, 1.0])
    else:
        g = rng.standard_normal((2, k.size))
        coef = 0.5 * n * np.sqrt(var) * (g[0] + 1j * g[1])  # E|A|^2 = 2 var
        if n % 2 == 0:
            coef[-1] = n * np.sqrt(var[-1]) * g[0, -1]
    coef[0] = 0.0
    z = np.fft.irfft(coef, n=n)
    x = np.arange(n) * dx
    return x, z


# --------------------------------------------------------------------------- simulation
@x64
def simulate(qc, x, z, speed, outputs=None):
    """Simulate a model driving over a sampled road profile (exact, FOH).

    Exact discretisation of the linear model for a piecewise-linear road
    between the samples, tyre damping included: the simulation the model's class
    registered (module docstring; the quarter car's,
    :mod:`suspopt.models.quarter_car_timedomain`; the half car's with the rear wheel
    on the same road L / v later, its own outputs, time grid and start,
    :mod:`suspopt.models.half_car_timedomain`), else any LinearModel's
    (:func:`suspopt.timedomain.linear.simulate_linear`).  Described below for the
    quarter car.

    Parameters
    ----------
    qc : QuarterCar, HalfCar or any LinearModel
        Parameters [SI]; any field may be an array: the whole batch is
        simulated at once (one ``jax.lax.scan`` over a stacked state).
    x : array_like (N,)
        Distance along the road [m], uniformly spaced, increasing.
    z : array_like (N,)
        Road height at ``x`` [m] (e.g. from :func:`road_profile`).
    speed : float
        Constant vehicle speed [m/s], > 0; time t = (x - x[0]) / speed,
        time step dt = dx / speed.
    outputs : sequence of str, optional
        Columns to return (default all of :data:`suspopt.models.quarter_car.OUTPUTS`).

    Returns
    -------
    pandas.DataFrame
        Columns ``time`` [s] and each output: ``sprung_accel`` [m/s^2],
        ``travel`` (z_u - z_s) [m], ``tyre_force`` (dynamic) [N],
        ``sprung_disp`` [m], ``unsprung_disp`` [m].  For a batch the frame is
        long: a leading integer column ``design`` (the C-order flat index into
        ``qc.shape``, which is stored in ``df.attrs["batch_shape"]``), N rows per
        design.  ``df.attrs`` also holds ``dt`` [s] and ``speed`` [m/s].

    Raises
    ------
    SuspoptError
        On bad input.
    ResourceLimitError
        If the states and outputs (:func:`simulation_bytes`) would exceed the
        memory budget (:mod:`suspopt.budget`); checked before they are allocated.
    """
    fast = simulation_of(qc)  # a model module's exact simulation (models.linear)
    if fast is None:
        if not isinstance(qc, LinearModel):
            raise SuspoptError(f"qc must be a QuarterCar, a HalfCar or a LinearModel, got "
                               f"{type(qc).__name__}")
        return simulate_linear(qc, x, z, speed, outputs)
    check_positive("speed", speed, " [m/s]")
    if np.ndim(speed) != 0:
        raise SuspoptError("speed must be one number [m/s] (one record); simulate several "
                           "speeds one by one")
    x, z, dx = check_track(x, z)
    return fast(qc, x, z, dx, float(speed), outputs, check_simulation_budget)


def check_simulation_budget(n_designs: int, n_samples: int, n_states: int, n_outputs: int,
                            what: str) -> None:
    """ResourceLimitError when a simulation (:func:`simulation_bytes`) would exceed the
    memory budget (:mod:`suspopt.budget`); ``what`` describes it."""
    check_memory(simulation_bytes(n_designs, n_samples, n_states, n_outputs), what,
                 "simulate fewer designs at a time, fewer outputs or a shorter record")
