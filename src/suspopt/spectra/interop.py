"""A model as a python-control system (issue 19, sec. 6): named inputs and outputs, delays by Padé.

:func:`to_control` returns a :class:`control.StateSpace` of one design of a
:class:`~suspopt.models.linear.LinearModel` (:func:`~suspopt.spectra.modal.state_space`:
state (q, q' - M^-1 C_r z_r), the road under each wheel as input) driven by the road
profile of each track at the foremost wheel: each wheel's input is that profile
delayed by tau_w = (x_front - x_w) / v, approximated by the Padé approximant of
order ``pade_order`` of e^(-s tau_w) (Golub & Van Loan, *Matrix Computations*, 4th
ed., 2013, sec. 9.3.1; ``control.pade``), exact for a model with one axle.  Inputs
are named ``road`` (one track) or ``road_left`` / ``road_right``, outputs by the
model's output names.

python-control (``pip install control``) is optional: without it :func:`to_control`
raises a :class:`~suspopt.errors.SuspoptError` saying so.
"""

from __future__ import annotations

import numpy as np

from ..errors import SuspoptError
from ..models.linear import LinearModel
from .engine import check_outputs, max_lag
from .kernel import check_speed
from .modal import state_space, track_groups

__all__ = ["to_control"]


def _control():
    try:
        import control
    except ImportError:
        raise SuspoptError("to_control needs python-control, which is not installed; "
                           "pip install control") from None
    return control


def _delays(control, tau, pade_order: int):
    """The W x W block-diagonal system of the wheels' delays (Padé; identity for 0)."""
    blocks = []
    for t in tau:
        if t == 0.0:
            blocks.append(control.ss([], [], [], [[1.0]]))
        else:
            num, den = control.pade(float(t), pade_order)
            blocks.append(control.tf2ss(control.tf(num, den)))
    return control.append(*blocks)


def to_control(model: LinearModel, outputs=None, speed=None, pade_order: int = 5):
    """python-control StateSpace of the first design of ``model`` (module docstring).

    Parameters
    ----------
    model : LinearModel
        The model (its first design if a batch).
    outputs : str or sequence of str, optional
        Output names (default all); each must have a proper state-space form (no direct
        response to the road's velocity).
    speed : float, optional
        Speed v [m/s]; needed when the wheels are at different positions (their delays).
    pade_order : int
        Order of each delay's Padé approximant (>= 1).

    Returns
    -------
    control.StateSpace
        Inputs ``road`` or ``road_left`` / ``road_right`` [m], outputs the model's names
        [their units]; named ``model.name``.
    """
    if not isinstance(model, LinearModel):
        raise SuspoptError(f"model = {type(model).__name__}: to_control needs a so.LinearModel")
    if isinstance(pade_order, bool) or not isinstance(pade_order, int | np.integer) \
            or pade_order < 1:
        raise SuspoptError(f"pade_order = {pade_order!r} must be a whole number >= 1")
    control = _control()
    names = model.output_names if outputs is None else check_outputs(model, outputs)[0]
    a, b, c, d = state_space(model, names)
    plant = control.ss(a, b, c, d)
    lag = max_lag(model)
    left, right = track_groups(model)
    tracks = [left] + ([right] if right else [])
    x = np.array([w.position for w in model.wheels])
    if lag > 0.0:
        if speed is None:
            raise SuspoptError(f"speed is None; {model.name}'s wheels meet the road at "
                               "different times: give speed [m/s] for their delays")
        v = float(np.ravel(check_speed(speed))[0])
        plant = plant * _delays(control, (x.max() - x) / v, int(pade_order))
    select = np.zeros((len(model.wheels), len(tracks)))
    for t, wheels in enumerate(tracks):
        select[list(wheels), t] = 1.0
    sys = plant * control.ss([], [], [], select)
    inputs = ["road"] if len(tracks) == 1 else ["road_left", "road_right"]
    return control.ss(sys.A, sys.B, sys.C, sys.D, inputs=inputs, outputs=list(names),
                      name=model.name)
