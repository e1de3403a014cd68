"""A segment of a route: its length, road and speed limit (:class:`Segment`).

Its own module so that :mod:`.route` (the :class:`~.route.Route`) and :mod:`.route_table`
(segments from table rows) both build on it without importing each other.  A segment
read from a GeoJSON route keeps its LineString (``geometry``) for a plan's map
(:func:`suspopt.io.geojson.plan_geojson`).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..errors import SuspoptError, check_positive
from ..roads.psd import check_road
from ..units import KMH

__all__ = ["Segment", "MAX_SPEED_LIMIT_KMH", "positive_scalar"]

#: Highest speed limit a segment may have [km/h].  The highest posted limits are 140 km/h
#: (several European motorways) and 160 km/h (Abu Dhabi - Al Ain, UAE); trucks are limited
#: to 90 km/h (EU Directive 92/6/EEC) and few road cars reach 300 km/h.  A segment without
#: a limit is given the vehicle's top speed; above 300 km/h a limit is a slip of units
#: (1e6 km/h was accepted and "certified" at 321 km/h; issue 16, section 5.4).
MAX_SPEED_LIMIT_KMH = 300.0


def positive_scalar(name: str, value, unit: str) -> float:
    """``value`` as a float when it is one number > 0, else SuspoptError naming it."""
    if isinstance(value, bool | np.bool_) or np.ndim(value) != 0:
        raise SuspoptError(f"{name} = {value!r} must be one number > 0{unit}")
    check_positive(name, value, unit)
    return float(value)


@dataclasses.dataclass(frozen=True)
class Segment:
    """One road type of a route.

    Parameters
    ----------
    name : str
        Segment name (a key of speed plans).
    length : float
        Length driven per trip [m]; > 0.
    road : road object
        Road spectrum (:class:`~suspopt.roads.psd.PowerLawRoad`,
        :class:`~suspopt.roads.psd.TabulatedRoad` or another object with ``psd(omega, speed)``).
    speed_limit : float
        Highest speed allowed [m/s]; > 0 and at most :data:`MAX_SPEED_LIMIT_KMH` (300 km/h).
    geometry : dict, optional
        Where the segment lies: a GeoJSON (RFC 7946) LineString or MultiLineString object
        of [longitude, latitude] positions (kept from a GeoJSON route table for the plan's
        map; not compared, not written to TOML).
    """

    name: str
    length: float
    road: Any
    speed_limit: float
    geometry: Any = dataclasses.field(default=None, compare=False, repr=False)

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise SuspoptError(f"segment name = {self.name!r} must be a non-empty string")
        length = positive_scalar(f"segment {self.name!r} length", self.length, " [m]")
        speed = positive_scalar(f"segment {self.name!r} speed_limit", self.speed_limit, " [m/s]")
        if speed > MAX_SPEED_LIMIT_KMH * KMH * (1 + 1e-12):
            raise SuspoptError(f"segment {self.name!r} speed_limit = {speed!r} m/s "
                               f"({speed / KMH:.6g} km/h) is above {MAX_SPEED_LIMIT_KMH:g} km/h, "
                               "faster than any road's limit; give the limit in km/h in a "
                               "route file (speed_limit_kmh), in m/s to Segment")
        check_road(self.road, f"segment {self.name!r} road")
        object.__setattr__(self, "length", length)
        object.__setattr__(self, "speed_limit", speed)
