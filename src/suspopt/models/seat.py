"""A driver's seat on the half car's body: seat plus driver as one mass.

ISO 2631-1:1997 (clause 5 and Annex B) and EU Directive 2002/44/EC (Annex B)
measure whole-body vibration at the seat surface, under the seated person:
vertical z weighted Wk, fore-aft x weighted Wd (k = 1.4 for health).  The
:class:`Seat` here is the simplest model that gives both at the seat: the seat
and the driver as one mass on a vertical spring and damper (the cushion or the
seat suspension) fixed to the body at ``position`` x forward of the centre of
gravity; the fore-aft acceleration is the kinematic ``height * theta''`` of a
point ``height`` above the pitch axis (the half car has no surge coordinate).

Typical values (orders of magnitude, for choosing inputs; not defaults):

* Seat cushion resonance: about 3-5 Hz vertical for conventional (foam and
  spring) car seats; about 1-2 Hz for suspension seats of trucks, buses and
  off-road machines, which are tuned below the 4-8 Hz band where Wk is largest
  (Griffin, Handbook of Human Vibration, 1990, ch. 12 "seating dynamics";
  Gillespie, Fundamentals of Vehicle Dynamics, 1992, ch. 5 on ride isolation;
  the laboratory methods are ISO 10326-1 and, for machines, ISO 7096).
  So with ``mass`` m the stiffness is k = m (2 pi f_seat)^2: 80 kg at 4 Hz is
  about 50 kN/m, at 1.5 Hz about 7 kN/m.
* Seat plus the driver's mass carried by the seat: about 60-110 kg (about 70-75 %
  of the body mass of a seated person rests on the cushion; Griffin 1990 ch. 8).
* Position: the front seats of a passenger car sit near the middle of the
  wheelbase, a little ahead of or behind the centre of gravity; a truck's or
  bus's driver sits near or ahead of the front axle (Wong, Theory of Ground
  Vehicles, ch. 7, on the pitch motion felt at different points of the body).
  The half car needs -b <= position <= a (between the axles).

Without ``stiffness`` the seat is rigid: its mass moves with the body at
x = ``position`` and the seat reads the body's vertical motion there.
"""

from __future__ import annotations

import dataclasses
import math

from ..errors import SuspoptError, check_finite, check_nonnegative, check_positive

__all__ = ["Seat", "SEAT_UNITS"]

#: Unit of each Seat field.
SEAT_UNITS = {"mass": "kg", "stiffness": "N/m", "damping": "Ns/m", "position": "m",
              "height": "m", "lateral_position": "m"}


def _number(name: str, value) -> float:
    """A finite Python float, or a SuspoptError naming ``name``."""
    if isinstance(value, bool):
        raise SuspoptError(f"{name} = {value!r} is not a number; a finite real "
                           f"[{SEAT_UNITS[name.rsplit('.', 1)[-1]]}] is required")
    check_finite(name, value, f" [{SEAT_UNITS[name.rsplit('.', 1)[-1]]}]")
    try:
        return float(value)
    except TypeError:
        raise SuspoptError(f"{name} must be one number, not an array; batch a seat through "
                           "HalfCar.replace(seat_...=array)") from None


@dataclasses.dataclass(frozen=True)
class Seat:
    """Seat plus driver on a vertical spring and damper fixed to the body [SI].

    Parameters
    ----------
    mass : float
        Seat plus the driver's mass it carries [kg]; > 0.  It is carried in
        addition to the half car's ``sprung_mass``.
    stiffness : float or None
        Vertical stiffness of the cushion or seat suspension [N/m]; > 0.  None:
        a rigid seat (its mass moves with the body at ``position``).
    damping : float
        Vertical damping of the seat [Ns/m]; >= 0; must be 0 for a rigid seat.
    position : float
        Where the seat is fixed, x [m] forward of the centre of gravity (the
        half car checks -b <= x <= a).
    height : float
        Height of the seat surface above the pitch axis [m] (any sign; the
        vehicle and the half car check -3 <= height <= 3 m,
        :data:`suspopt.models.vehicle.HALF_CAR_DATA_RANGES`); the fore-aft seat
        acceleration is ``height * theta''``.
    lateral_position : float
        y of the seat [m], left of the centreline positive (default 0: on the centreline);
        used by the full car (:class:`suspopt.models.full_car.FullCar`, which checks that it
        lies inside the body's footprint and reads seat_accel_y = -height * phi''); the
        pitch-plane half car has no lateral axis and ignores it.

    Notes
    -----
    Natural frequency of the seat on a rigid floor: f = sqrt(k / m) / (2 pi)
    (:attr:`natural_frequency`).  Typical values and their sources are in the
    module docstring.
    """

    mass: float
    stiffness: float | None = None
    damping: float = 0.0
    position: float = 0.0
    height: float = 0.0
    lateral_position: float = 0.0

    def __post_init__(self):
        mass = _number("seat.mass", self.mass)
        check_positive("seat.mass", mass, " [kg]")
        object.__setattr__(self, "mass", mass)
        if self.stiffness is not None:
            k = _number("seat.stiffness", self.stiffness)
            check_positive("seat.stiffness", k, " [N/m]")
            object.__setattr__(self, "stiffness", k)
        d = _number("seat.damping", self.damping)
        check_nonnegative("seat.damping", d, " [Ns/m]")
        if self.stiffness is None and d != 0.0:
            raise SuspoptError(f"seat.damping = {d!r} Ns/m needs seat.stiffness: a rigid seat "
                               "(stiffness None) has no damper; give both or neither")
        object.__setattr__(self, "damping", d)
        object.__setattr__(self, "position", _number("seat.position", self.position))
        object.__setattr__(self, "height", _number("seat.height", self.height))
        object.__setattr__(self, "lateral_position",
                           _number("seat.lateral_position", self.lateral_position))

    @property
    def rigid(self) -> bool:
        """True for a rigid seat (no stiffness given)."""
        return self.stiffness is None

    @property
    def natural_frequency(self) -> float:
        """Seat-on-rigid-floor natural frequency sqrt(k / m) / (2 pi) [Hz]; inf if rigid."""
        if self.stiffness is None:
            return math.inf
        return math.sqrt(self.stiffness / self.mass) / (2.0 * math.pi)

    @classmethod
    def from_frequency(cls, mass: float, frequency_hz: float, damping_ratio: float = 0.0,
                       position: float = 0.0, height: float = 0.0,
                       lateral_position: float = 0.0) -> Seat:
        """A seat tuned to ``frequency_hz`` [Hz] with ``damping_ratio`` [-] on a rigid floor.

        k = m (2 pi f)^2 and d = 2 zeta sqrt(k m) (single-degree-of-freedom
        oscillator; e.g. Gillespie 1992, ch. 5).
        """
        check_positive("frequency_hz", frequency_hz, " [Hz]")
        f = float(frequency_hz)
        check_nonnegative("damping_ratio", damping_ratio, " [-]")
        m = _number("seat.mass", mass)
        check_positive("seat.mass", m, " [kg]")
        k = m * (2.0 * math.pi * f) ** 2
        return cls(mass=m, stiffness=k, damping=2.0 * float(damping_ratio) * math.sqrt(k * m),
                   position=position, height=height, lateral_position=lateral_position)
