"""The co-design's scan of its design box, which does not depend on the limits.

:func:`scan_box` evaluates the mean squares of every design of an n^d grid over the box
(:func:`~.optimise.power_coefficients`); :class:`CodesignScan` keeps them, so that
:func:`suspopt.codesign` under several limits (the report's free and travel-limited
co-designs) scans once (``codesign(..., scan=...)``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..budget import check_memory
from ..errors import SuspoptError
from ..models.vehicle import QuarterCar
from .optimise import power_coefficients
from .route import Route

__all__ = ["CodesignScan", "scan_box", "check_scan", "check_scan_points", "load_scaled"]


def load_scaled(coef, batch, load):
    """``coef`` with its tyre-force mean squares scaled by (load / F_b)^2, F_b = (m_s + m_u) g
    the static wheel load [N] of each design of ``batch``: a tyre-force ratio limit
    r F_b then reads r ``load`` for every design, also where the design changes a mass."""
    ratio = (load / np.asarray(batch.static_wheel_load, float)) ** 2
    return {**coef, "tyre_force": np.asarray(coef["tyre_force"]) * ratio}


def check_scan_points(scan_points, d, grid) -> int:
    """Points per axis of an n^d scan (default 65, 21, 7 for 1, 2, more fields), checked
    (a whole number >= 3 whose scan fits the memory budget, :mod:`suspopt.budget`)."""
    if scan_points is None:
        n = {1: 65, 2: 21}.get(d, 7)
    elif isinstance(scan_points, bool | np.bool_) or not float(scan_points).is_integer():
        raise SuspoptError(f"scan_points = {scan_points!r} must be a whole number >= 3")
    else:
        n = int(scan_points)
    if n < 3:
        raise SuspoptError(f"scan_points = {scan_points!r} must be >= 3")
    # the scan holds about ten arrays of (designs x quadrature nodes) float64 at once
    check_memory(float(n) ** d * grid.size * 8.0 * 10.0,
                 f"a codesign scan of {n}^{d} designs",
                 "use fewer scan points (the default 21 per axis is usually enough; the "
                 "gradient refinement does the rest)")
    return n


def scan_box(qc, route, fields, lo_b, hi_b, n, grid):
    """The n^d grid over the box and its designs' mean squares (limit-free, load-scaled)."""
    axes = [np.linspace(a, b, n) for a, b in zip(lo_b, hi_b, strict=True)]
    mesh = np.meshgrid(*axes, indexing="ij")
    batch = qc.replace(**{f: m for f, m in zip(fields, mesh, strict=True)})
    load = float(qc.static_wheel_load)
    return axes, load_scaled(power_coefficients(batch, route, grid), batch, load)


@dataclasses.dataclass(frozen=True, eq=False)
class CodesignScan:
    """The coarse scan of a co-design's box, which does not depend on the limits
    (:func:`suspopt.trips.codesign.codesign_scan`): ``codesign(..., scan=s)`` reuses it
    for the same corner, Route object, box, rule and points per axis under any limits.
    ``axes``: the grid of each field [SI]; ``coef``: output -> mean squares per segment
    and design (the tyre force load-scaled, :func:`load_scaled`)."""

    corner: QuarterCar
    route: Route
    fields: tuple
    lo: np.ndarray
    hi: np.ndarray
    grid: object
    axes: list
    coef: dict


def check_scan(scan, qc, route, fields, lo_b, hi_b, grid, scan_points):
    """``scan`` if it is the CodesignScan of these arguments, else SuspoptError."""
    if not isinstance(scan, CodesignScan):
        raise SuspoptError(f"scan must be a CodesignScan (codesign_scan), got "
                           f"{type(scan).__name__}")
    same = (scan.route is route and scan.fields == fields and np.array_equal(scan.lo, lo_b)
            and np.array_equal(scan.hi, hi_b) and (grid is None or grid is scan.grid)
            and (scan_points is None or int(scan_points) == len(scan.axes[0]))
            and all(float(getattr(scan.corner, f)) == float(getattr(qc, f))
                    for f in QuarterCar.field_names()))
    if not same:
        raise SuspoptError("scan was computed for another corner, Route object, bounds, grid "
                           "or scan_points than this codesign's; compute it with "
                           "suspopt.trips.codesign.codesign_scan of the same arguments")
    return scan
