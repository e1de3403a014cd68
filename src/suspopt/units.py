"""Units: the one place for conversion factors and the unit of every named quantity.

SI inside; km/h only where a person reads or types (DESIGN.md, Conventions).
"""

from __future__ import annotations

__all__ = ["KMH", "kmh_to_ms", "ms_to_kmh", "QUARTER_CAR_UNITS", "NONNEGATIVE_FIELDS"]

#: Metres per second in one km/h [m/s per km/h].
KMH = 1.0 / 3.6

#: Unit of each QuarterCar field (report Table/Eqs. 1-4 symbols m_s, m_u, c_s, d_s, c_t, d_t).
QUARTER_CAR_UNITS = {"sprung_mass": "kg", "unsprung_mass": "kg", "spring_stiffness": "N/m",
                     "damping": "Ns/m", "tyre_stiffness": "N/m", "tyre_damping": "Ns/m"}

#: QuarterCar fields that may be zero (the others must be > 0).
NONNEGATIVE_FIELDS = frozenset({"damping", "tyre_damping"})


def kmh_to_ms(speed_kmh):
    """Speed [km/h] -> [m/s]."""
    return speed_kmh * KMH


def ms_to_kmh(speed):
    """Speed [m/s] -> [km/h]."""
    return speed / KMH
