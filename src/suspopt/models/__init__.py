"""Models: the LinearModel contract (:mod:`.linear`) and the vehicle models that meet it.

:mod:`.vehicle` (the car's data, a corner's quarter car), :mod:`.quarter_car`
(its closed-form transfer functions and modes), :mod:`.half_car` (the pitch-plane half
car, a LinearModel: its fields and exact transfer polynomials), :mod:`.half_car_dynamics`
(its second-order matrices) and :mod:`.half_car_modes` (its modes and state space),
:mod:`.full_car` (a LinearModel), :mod:`.seat` (the driver's seat),
:mod:`.polynomial_ops` (exact polynomial arithmetic of the half car's transfer
functions).  No file I/O here.
"""

# Each model module registers itself (Vehicle.half_car / full_car, so.modes of a HalfCar).
from . import full_car, half_car, half_car_modes  # noqa: F401, E402
