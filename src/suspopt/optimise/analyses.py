"""Analyses of a two-axle model: wheelbase-filter notches and the flat-ride study.

What the report used to compute in its own layer (issue 17: "the report calls the
public API only"), now written once, on the public entry points
(:func:`suspopt.frequency_response`, :func:`suspopt.rms`), for any model with a
front and a rear axle and the fields ``wheelbase``, ``sprung_mass``,
``cog_to_front_axle``, ``cog_to_rear_axle``, ``front_``/``rear_spring_stiffness`` and
``front_``/``rear_tyre_stiffness`` (the half car today; a full car that names its axles
so too).

**Wheelbase filtering.**  Every response of a two-axle model is
H = H_f + H_r exp(-j omega L / v).  For a car symmetric about its centre of gravity
(a = b, equal axles) and dynamic index 1, H_r = H_f for heave and H_r = -H_f for
pitch, so heave vanishes where omega L / v = (2k + 1) pi and pitch where
omega L / v = 2 k pi::

    f_heave,k = (2k + 1) v / (2L),    f_pitch,k = k v / L    (k = 0, 1, ...; k >= 1 for pitch)

(Gillespie, Fundamentals of Vehicle Dynamics, 1992, ch. 5, "wheelbase filtering";
Wong, Theory of Ground Vehicles, ch. 7).  :func:`symmetric_notches` gives these;
:func:`find_notches` finds where the computed |H| of any car has its least value in
each notch's window (f_k +- v / (4L)), so an asymmetric car's notches are marked where
they are.

**Flat ride** (:func:`flat_ride`): pitch and seat comfort over a grid of front and
rear ride frequencies and along the line of the car's own mean ride frequency,
against Olley's flat-ride rule (the rear ride frequency some 10-30 % above the
front; Gillespie 1992 ch. 5 "Olley's criteria"; Milliken & Milliken, Chassis Design,
2002, ch. 5).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from .._jax import x64
from ..errors import SuspoptError
from ..spectra.response import frequency_response, rms

__all__ = ["NOTCH_POINTS", "OLLEY_RATIO", "FLAT_RIDE_SPAN", "FLAT_RIDE_POINTS",
           "FLAT_RIDE_RATIOS", "FLAT_RIDE_OBJECTIVES", "OWN_DESIGN", "GRID_BEST", "LINE_BEST",
           "symmetric_notches", "gain", "find_notches", "corner_sprung_masses",
           "ride_frequency", "spring_for_ride_frequency", "SEAT_FACTORS", "FlatRide", "flat_ride"]

#: Frequencies of every evaluation of |H| by :func:`gain` (one shape: one compile per
#: output, shared by a figure's axis and every step of the notch search).
NOTCH_POINTS = 3000
#: Olley's flat-ride rule: rear / front ride frequency [-] (Gillespie 1992 ch. 5).
OLLEY_RATIO = (1.1, 1.3)
#: Flat-ride grid: each ride frequency over (1 -+ span) x the car's own, points per axis.
FLAT_RIDE_SPAN = 0.35
FLAT_RIDE_POINTS = 21
#: Rear / front ride-frequency ratios [-] along the line of the car's own mean frequency.
FLAT_RIDE_RATIOS = np.geomspace(0.6, 2.0, 71)
#: Flat-ride objectives: column -> what it is (rms over the band).
FLAT_RIDE_OBJECTIVES = {
    "pitch_accel_rms": "rms pitch acceleration [rad/s²]",
    "seat_value": "seat vibration max(a_wz, 1.4 a_wx) [m/s²]",
}
#: ISO 2631-1 (1997) 7.2.3 health multiplying factors of the seat axes, k_z = 1, k_x = 1.4.
SEAT_FACTORS = {"z": 1.0, "x": 1.4}
#: Labels of the flat-ride summary's designs.
OWN_DESIGN, GRID_BEST, LINE_BEST = "own", "grid best", "best at the own mean ride frequency"


# --------------------------------------------------------------------------- notches
def symmetric_notches(wheelbase: float, speed: float, f_min: float, f_max: float) -> dict:
    """The wheelbase-filter zeros of a symmetric car in [f_min, f_max] [Hz] (module docstring).

    Returns ``{"heave": (2k + 1) v / (2L), "pitch": k v / L (k >= 1)}``, arrays [Hz];
    ``wheelbase`` L [m], ``speed`` v [m/s].
    """
    period = speed / wheelbase  # [Hz]: |H|^2 oscillates with period v / L in f
    k = np.arange(0, int(f_max / period) + 2)
    heave, pitch = (k + 0.5) * period, k[1:] * period
    return {"heave": heave[(heave >= f_min) & (heave <= f_max)],
            "pitch": pitch[(pitch >= f_min) & (pitch <= f_max)]}


@x64
def gain(model, output: str, speed: float, f_hz) -> np.ndarray:
    """|H(j 2 pi f)| of ``output`` at ``f_hz`` [Hz] (:func:`suspopt.frequency_response`).

    Evaluated in blocks of :data:`NOTCH_POINTS` frequencies (the last one padded), so
    every call of one model and output reuses one compiled kernel.
    """
    f = np.asarray(f_hz, dtype=float)
    flat = f.ravel()
    n = NOTCH_POINTS
    out = np.empty(flat.size)
    for start in range(0, flat.size, n):
        block = flat[start:start + n]
        padded = np.concatenate([block, np.full(n - block.size, block[-1])])
        out[start:start + block.size] = np.abs(np.asarray(
            frequency_response(model, padded, output, speed=speed)))[:block.size]
    return out.reshape(f.shape)


def _zoom(model, output, speed, windows, points: int = 257, rtol: float = 1e-12):
    """Each window's (f, |H|, max |H|) of the least |H|, or None on the window's edge.

    A log grid of ``points`` per window, then repeated zooms (a uniform grid of
    ``points`` between the best node's neighbours) until the bracket is below ``rtol``
    of f: every window of a step in one :func:`gain` call.
    """
    grids = np.array([np.geomspace(lo, hi, points) for lo, hi in windows])
    g = gain(model, output, speed, grids)
    i = np.argmin(g, axis=1)
    inside = (i > 0) & (i < points - 1)
    rows = np.arange(len(windows))
    lo, hi = grids[rows, np.maximum(i - 1, 0)], grids[rows, np.minimum(i + 1, points - 1)]
    best_f, best_g = grids[rows, i], g[rows, i]
    while np.any((hi - lo) > rtol * best_f):
        zg = np.linspace(lo, hi, points, axis=1)
        zv = gain(model, output, speed, zg)
        j = np.argmin(zv, axis=1)
        better = zv[rows, j] <= best_g
        best_f = np.where(better, zg[rows, j], best_f)
        best_g = np.where(better, zv[rows, j], best_g)
        lo = zg[rows, np.maximum(j - 1, 0)]
        hi = zg[rows, np.minimum(j + 1, points - 1)]
    return [(float(best_f[k]), float(best_g[k]), float(g[k].max())) if inside[k] else None
            for k in rows]


def find_notches(model, output: str, speed: float, f_min: float = 0.1,
                 f_max: float = 50.0) -> list[dict]:
    """Where the computed |H| of ``output`` of a two-axle ``model`` has its notches.

    For each zero f_k of :func:`symmetric_notches` (both families, L the model's
    ``wheelbase``) the window f_k +- v / (4L) (within [f_min, f_max] [Hz]) is searched
    for the least |H| (:func:`_zoom`, to 1e-12 of f); a window whose least |H| on its
    first grid lies on its edge has no notch.

    Returns
    -------
    list of dict
        ``family`` ("heave" or "pitch"), ``symmetric_hz`` f_k [Hz], ``notch_hz`` [Hz],
        ``gain`` |H| there [output unit per m], ``depth_db`` = 20 log10(|H| / max |H|
        in the window) [dB]; sorted by ``notch_hz``.
    """
    wheelbase = float(model.wheelbase)
    half = 0.25 * speed / wheelbase
    zeros = [(family, float(fk)) for family, freqs in
             symmetric_notches(wheelbase, speed, f_min, f_max).items() for fk in freqs]
    if not zeros:
        return []
    windows = [(max(fk - half, f_min), min(fk + half, f_max)) for _, fk in zeros]
    rows = []
    for (family, fk), found in zip(zeros, _zoom(model, output, speed, windows), strict=True):
        if found is not None:
            fx, gx, gmax = found
            rows.append({"family": family, "symmetric_hz": fk, "notch_hz": fx, "gain": gx,
                         "depth_db": 20.0 * math.log10(max(gx, 1e-300) / gmax)})
    return sorted(rows, key=lambda r: r["notch_hz"])


# --------------------------------------------------------------------------- flat ride
def corner_sprung_masses(model) -> tuple[float, float]:
    """Sprung mass per wheel over the front and rear axle, M b / (2L) and M a / (2L) [kg].

    The report's split (:meth:`suspopt.models.vehicle.Vehicle.corner`); a seat is not
    counted.
    """
    M, a, b = (float(getattr(model, n)) for n in ("sprung_mass", "cog_to_front_axle",
                                                  "cog_to_rear_axle"))
    return M * b / (2 * (a + b)), M * a / (2 * (a + b))


def ride_frequency(spring, sprung_mass, tyre):
    """Ride frequency sqrt(RR / m_s) / (2 pi) [Hz], ride rate RR = k k_t / (k + k_t) [N/m].

    The report's Eq. 23 (springs in series); Gillespie 1992, ch. 5 (ride rate).
    ``spring`` and ``tyre`` per wheel [N/m], ``sprung_mass`` per wheel [kg].
    """
    k, kt = np.asarray(spring, dtype=float), np.asarray(tyre, dtype=float)
    return np.sqrt(k * kt / (k + kt) / np.asarray(sprung_mass, dtype=float)) / (2 * np.pi)


def spring_for_ride_frequency(f_hz, sprung_mass, tyre):
    """The spring [N/m] that gives ride frequency ``f_hz`` [Hz] (the inverse of
    :func:`ride_frequency`): RR = m_s (2 pi f)^2, k = RR k_t / (k_t - RR).

    Raises
    ------
    SuspoptError
        Where RR >= k_t (no spring in series with the tyre is that stiff).
    """
    rr = np.asarray(sprung_mass, dtype=float) * (2 * np.pi * np.asarray(f_hz, dtype=float)) ** 2
    kt = float(tyre)
    if np.any(rr >= kt):
        raise SuspoptError(f"a ride frequency of {float(np.max(f_hz)):.3g} Hz needs a ride rate "
                           f"above the tyre stiffness {kt:g} N/m; no spring gives it")
    return rr * kt / (kt - rr)


@dataclasses.dataclass
class FlatRide:
    """The flat-ride study: a grid over front x rear ride frequency and the mean line.

    Attributes
    ----------
    front_hz, rear_hz : ndarray (n,)
        Grid axes: ride frequencies [Hz]; the car's own at the middle.
    grid : dict column -> ndarray (n, n)
        ``front_spring_stiffness``, ``rear_spring_stiffness`` [N/m],
        ``pitch_accel_rms`` [rad/s^2], ``seat_a_wz`` (Wk), ``seat_a_wx`` (Wd) and
        ``seat_value`` = max(a_wz, 1.4 a_wx) [m/s^2]; rows front, columns rear.
    line : DataFrame
        Along f_f f_r = f_0^2 (f_0 the car's own geometric-mean ride frequency):
        ``ratio`` f_r / f_f, the springs, the frequencies and the columns of ``grid``.
    summary : DataFrame
        The car's own design and, per objective, the best on the grid and on the line
        (``at_edge``: on the grid's boundary or the line's end, so not a minimum of the
        box), with ``within_olley`` (the ratio inside :data:`OLLEY_RATIO`).
    own : dict
        The car's own springs [N/m] and ride frequencies [Hz].
    """

    front_hz: np.ndarray
    rear_hz: np.ndarray
    grid: dict
    line: Any
    summary: Any
    own: dict


def _ride_designs(own_hz):
    """Front and rear ride frequencies [Hz]: the grid (n x n, flattened), then the line."""
    n = FLAT_RIDE_POINTS
    scale = np.linspace(1 - FLAT_RIDE_SPAN, 1 + FLAT_RIDE_SPAN, n)
    ff, fr = own_hz[0] * scale, own_hz[1] * scale
    f0 = math.sqrt(own_hz[0] * own_hz[1])
    r = FLAT_RIDE_RATIOS
    FF, FR = np.meshgrid(ff, fr, indexing="ij")
    return ff, fr, np.concatenate([FF.ravel(), f0 / np.sqrt(r)]), np.concatenate(
        [FR.ravel(), f0 * np.sqrt(r)])


@x64
def _flat_ride_rms(batch, road, speed) -> dict:
    """rms pitch, a_wz (Wk), a_wx (Wd) of every design of ``batch`` (:func:`suspopt.rms`,
    one call for the three outputs) and the seat value max(k_z a_wz, k_x a_wx)."""
    r = rms(batch, road, speed, ("pitch_accel", "seat_accel_z", "seat_accel_x"),
            weighting={"seat_accel_z": "Wk", "seat_accel_x": "Wd"})
    p, z, x = (np.asarray(r[o]) for o in ("pitch_accel", "seat_accel_z", "seat_accel_x"))
    return {"pitch_accel_rms": p, "seat_a_wz": z, "seat_a_wx": x,
            "seat_value": np.maximum(SEAT_FACTORS["z"] * z, SEAT_FACTORS["x"] * x)}


def _summary_row(label, objective, ff, fr, kf, kr, values, i, edge=False) -> dict:
    ratio = fr[i] / ff[i]
    return {"design": label, "objective": objective, "at_edge": bool(edge),
            "front_spring_stiffness": kf[i],
            "rear_spring_stiffness": kr[i], "front_ride_hz": ff[i], "rear_ride_hz": fr[i],
            "ratio_rear_to_front": ratio,
            "within_olley": bool(OLLEY_RATIO[0] <= ratio <= OLLEY_RATIO[1]),
            **{c: float(v[i]) for c, v in values.items()}}


def flat_ride(model, road, speed: float) -> FlatRide:
    """Pitch and seat comfort over front x rear ride frequency (module docstring).

    ``model`` a two-axle model with a seat (one design), ``road`` and ``speed`` [m/s]
    those of the study.

    The grid: each ride frequency over (1 -+ :data:`FLAT_RIDE_SPAN`) x the car's own,
    :data:`FLAT_RIDE_POINTS` per axis; the line: the ratios :data:`FLAT_RIDE_RATIOS` at
    the car's own geometric-mean ride frequency.  Springs from
    :func:`spring_for_ride_frequency`, everything else the car's own.  The summary
    holds, per objective of :data:`FLAT_RIDE_OBJECTIVES`, the grid's and the line's
    least value and the car's own design.
    """
    import pandas as pd

    masses = corner_sprung_masses(model)
    kt = (float(model.front_tyre_stiffness), float(model.rear_tyre_stiffness))
    own_k = (float(model.front_spring_stiffness), float(model.rear_spring_stiffness))
    own_hz = tuple(float(ride_frequency(own_k[i], masses[i], kt[i])) for i in (0, 1))
    ff_axis, fr_axis, ff, fr = _ride_designs(own_hz)
    kf = spring_for_ride_frequency(ff, masses[0], kt[0])
    kr = spring_for_ride_frequency(fr, masses[1], kt[1])
    centre = (FLAT_RIDE_POINTS // 2) * (FLAT_RIDE_POINTS + 1)
    kf[centre], kr[centre] = own_k  # the own design exactly (not through the inverse)
    values = _flat_ride_rms(model.replace(front_spring_stiffness=kf, rear_spring_stiffness=kr),
                            road, speed)
    n2 = FLAT_RIDE_POINTS ** 2
    springs = {"front_spring_stiffness": kf, "rear_spring_stiffness": kr}
    grid = {c: v[:n2].reshape(FLAT_RIDE_POINTS, FLAT_RIDE_POINTS)
            for c, v in {**springs, **values}.items()}
    line = pd.DataFrame({"ratio_rear_to_front": fr[n2:] / ff[n2:],
                         "front_spring_stiffness": kf[n2:], "rear_spring_stiffness": kr[n2:],
                         "front_ride_hz": ff[n2:], "rear_ride_hz": fr[n2:],
                         **{c: v[n2:] for c, v in values.items()}})
    rows = [_summary_row(OWN_DESIGN, "", ff, fr, kf, kr, values, centre)]
    last = FLAT_RIDE_POINTS - 1
    for obj in FLAT_RIDE_OBJECTIVES:
        i = int(np.argmin(values[obj][:n2]))
        rows.append(_summary_row(GRID_BEST, obj, ff, fr, kf, kr, values, i,
                                 edge=bool({i // FLAT_RIDE_POINTS, i % FLAT_RIDE_POINTS}
                                           & {0, last})))
        j = int(np.argmin(values[obj][n2:]))
        rows.append(_summary_row(LINE_BEST, obj, ff, fr, kf, kr, values, n2 + j,
                                 edge=j in (0, len(FLAT_RIDE_RATIOS) - 1)))
    return FlatRide(front_hz=ff_axis, rear_hz=fr_axis, grid=grid, line=line,
                    summary=pd.DataFrame(rows),
                    own={"front_spring_stiffness": own_k[0], "rear_spring_stiffness": own_k[1],
                         "front_ride_hz": own_hz[0], "rear_ride_hz": own_hz[1]})
