"""A SuspoptWarning points at the user's line, not at a wrapper inside the package.

The same check is reached through different depths (``so.rms`` of a quarter car, of a
half car, of any LinearModel, ``so.sweep``); before :func:`suspopt.errors.warn` a fixed
``stacklevel`` attributed the warning to ``_jax.py`` or ``spectra/response.py``.
"""

from __future__ import annotations

import sys
import warnings

import pytest
from models_for_tests import seated_model

import suspopt as so
from suspopt.errors import SuspoptWarning

ROAD = so.PowerLawRoad(severity=10e-6, waviness=2.5)
V = 20.0


def _located(call) -> list:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SuspoptWarning)
        call()
    return [(w.filename, str(w.message)) for w in caught
            if issubclass(w.category, SuspoptWarning)]


def _quarter_car_rms():
    so.rms(so.reference_car().corner("front").replace(damping=0.0), ROAD, V, "sprung_accel")


def _quarter_car_sweep():
    so.sweep(so.reference_car().corner("front"), road=ROAD, speed=[V], damping=[0.0, 1000.0])


def _half_car_rms():
    hc = so.reference_car().half_car().replace(front_damping=0.0, rear_damping=0.0)
    so.rms(hc, ROAD, V, hc.output_names[0])


def _model_rms():
    so.rms(seated_model().replace(damping=0.0, seat_damping=0.0), ROAD, V, "travel")


@pytest.mark.parametrize("call", [_quarter_car_rms, _quarter_car_sweep, _half_car_rms,
                                  _model_rms])
def test_an_infinite_mean_square_warns_at_the_callers_line(call):
    located = _located(call)
    assert located, "no SuspoptWarning"
    for filename, message in located:
        assert "infinite mean square" in message
        assert filename == __file__, f"warned at {filename}"


def test_warn_outside_any_package_call_points_at_its_caller():
    from suspopt.errors import warn

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SuspoptWarning)
        warn("a test"); line = sys._getframe().f_lineno  # noqa: E702
    assert [(w.filename, w.lineno, str(w.message)) for w in caught] == [(__file__, line,
                                                                        "a test")]
