"""The spectral entry points of every model: one signature, the model's registered path.

``so.mean_square``, ``so.rms``, ``so.response_psd``, ``so.frequency_response``,
``so.seat_exposure``, ``so.modes`` and ``so.state_space`` take a QuarterCar (its closed
forms, :mod:`suspopt.spectra.kernel`), a HalfCar (its transfer polynomials with the
wheelbase delay, :mod:`suspopt.spectra.polynomial`) or any
:class:`~suspopt.models.linear.LinearModel` (the modal path,
:mod:`suspopt.spectra.engine`), and call what the model's class registered
(:mod:`suspopt.spectra.registry`; issue 17).  The response PSD and mean square are the
report's Eqs. 25-26::

    G_y(omega) = |W(omega)|^2 |H_y(j omega)|^2 G_zr(omega; v)        [unit^2/(rad/s)]
    E[y^2] = integral G_y d omega ~= sum_i G_y(omega_i) w_i          [unit^2]
"""

from __future__ import annotations

from .._jax import x64
from ..errors import SuspoptError
from . import (  # noqa: F401 - each registers its model's paths
    delay_moments,
    engine,
    kernel,
    polynomial,
    sweep_kernel,
)
from .kernel import rms_of
from .registry import entry_point

__all__ = ["mean_square", "rms", "response_psd", "frequency_response", "seat_exposure",
           "modes", "state_space", "rms_of"]


def _model(model, qc):
    """(the model, its argument's name): ``qc=`` is the quarter car's keyword of earlier
    versions, kept for scripts written against them."""
    if qc is not None:
        if model is not None:
            raise SuspoptError("give the model once: as model (first argument) or qc=, "
                               "not both")
        return qc, "qc"
    if model is None:
        raise SuspoptError("model is None; give a QuarterCar, HalfCar or so.LinearModel")
    return model, "model"


@x64
def mean_square(model=None, road=None, speed=None, output="sprung_accel", grid=None,
                weighting=None, *, qc=None):
    """Mean square of ``output`` [unit^2] (the report's Eq. 26); arguments as :func:`rms`."""
    model, arg = _model(model, qc)
    return entry_point(model, "mean_square", arg)(model, road, speed, output, grid, weighting)


@x64
def rms(model=None, road=None, speed=None, output="sprung_accel", grid=None, weighting=None,
        *, qc=None):
    """Root-mean-square response of any model to a random road (Eqs. 25-26).

    rms = sqrt( sum_i |W|^2 |H(j omega_i)|^2 G_zr(omega_i; v) w_i )

    Parameters
    ----------
    model : QuarterCar, HalfCar or LinearModel
        Parameters [SI]; any field may be an array (the result has the batch shape).
    road : PowerLawRoad or other road
        Road spectrum (fields may be arrays too).
    speed : float or array_like
        Vehicle speed [m/s], 0 < v <= :data:`~suspopt.spectra.kernel.MAX_SPEED`.
    output : str or tuple of str
        A name of the model's outputs (the quarter car's default "sprung_accel"); a tuple
        gives a dict sharing one evaluation.
    grid : FrequencyGrid, optional
        Quadrature rule; default the model's own (QuarterCar: :meth:`FrequencyGrid.default`;
        HalfCar: :func:`~suspopt.spectra.polynomial.half_car_grid`; LinearModel:
        :func:`~suspopt.spectra.engine.default_rule`, sized by its delays and checked
        against its exact poles).
    weighting : str or mapping, optional
        ISO 2631-1 weighting name (e.g. "Wk"), applied to the m/s^2 outputs (the quarter
        car's sprung_accel), or a mapping output -> name.

    Returns
    -------
    float, ndarray or dict
        rms value(s) in the output's unit.

    Raises
    ------
    SuspoptError
        Bad arguments (each names the field); a model of a class with no spectral path;
        a mode outside the band.  An undamped design's mean square is inf (with a
        warning), a lightly damped one's is re-integrated on a refined rule.
    """
    return rms_of(mean_square(model, road, speed, output, grid, weighting, qc=qc))


@x64
def response_psd(model=None, road=None, speed=None, output=None, f_hz=None, weighting=None,
                 *, qc=None):
    """Response PSD G_y(omega) [unit^2/(rad/s)] at ``f_hz`` [Hz] (Eq. 25); shape: the batch
    shape + ``np.shape(f_hz)``; a tuple of outputs gives a dict; weighting as :func:`rms`."""
    model, arg = _model(model, qc)
    return entry_point(model, "response_psd", arg)(model, road, speed, output, f_hz, weighting)


@x64
def frequency_response(model, f_hz, output: str, speed=None):
    """H(j omega) of ``output`` to the road at ``f_hz`` [Hz], complex (batch + f shape);
    models with several wheels need ``speed`` [m/s] (their delays)."""
    return entry_point(model, "frequency_response")(model, f_hz, output, speed)


def seat_exposure(model, road, speed, grid=None, hours=None):
    """Whole-body vibration on the model's ISO 2631-1 axes (EU 2002/44/EC Annex B): the
    weighted rms of each axis's output and the highest k a_w, its binding axis; ``hours``
    gives A(8)."""
    return entry_point(model, "seat_exposure")(model, road, speed, grid, hours)


def modes(model) -> dict:
    """The model's exact modes (natural and damped frequency [Hz], damping ratio [-])."""
    return entry_point(model, "modes")(model)


def state_space(model, output):
    """(A, B, C, D) of one design of ``model`` for ``output`` (state and inputs as the
    model's class documents them)."""
    return entry_point(model, "state_space")(model, output)
