"""The package's exception types.

Every bad input raises :class:`SuspoptError` (a :class:`ValueError`) whose
message names the field, the value given and what is allowed.  A limit that no
plan or design can meet raises :class:`InfeasibleError`, a subclass, whose
message states the best value that can be reached.  What the package warns of
(an infinite mean square, a result it could not resolve) is a
:class:`SuspoptWarning`, which the CLI prints as one line on stderr.
"""

from __future__ import annotations

import os
import sys
import warnings

__all__ = ["SuspoptError", "InfeasibleError", "ResourceLimitError", "SuspoptWarning", "warn",
           "check_finite",
           "check_positive", "check_nonnegative", "describe", "shorten", "MAX_ECHO"]

#: Longest echo of a user's value in a message [characters].
MAX_ECHO = 80


class SuspoptError(ValueError):
    """Bad input to suspopt: names the field, the value and what is allowed."""


class InfeasibleError(SuspoptError):
    """A limit that no admissible plan or design can meet.

    Attributes
    ----------
    best : float or None
        The lowest value of the limited quantity that any admissible plan reaches.
    """

    def __init__(self, message: str, best: float | None = None):
        super().__init__(message)
        self.best = best


class ResourceLimitError(SuspoptError):
    """A request whose estimated memory or work exceeds the resource budget (see budget.py)."""


class SuspoptWarning(RuntimeWarning):
    """A warning of the package's own (e.g. an infinite mean square of an undamped design).

    A :class:`RuntimeWarning`, so ``warnings.simplefilter("error", RuntimeWarning)``
    still catches it; the CLI shows each as one line on stderr while it silences
    numpy's floating-point RuntimeWarnings.
    """


#: The package's folder: frames in files under it are the package's own.
_PACKAGE = os.path.dirname(os.path.abspath(__file__)) + os.sep


def warn(message, category=SuspoptWarning) -> None:
    """Warn ``message`` (a :class:`SuspoptWarning`), attributed to the first caller outside
    the package: the user's line (``so.rms(...)`` in their script), whatever the depth of
    the call inside the package (a fixed ``stacklevel`` pointed at a wrapper of ours where
    the same check is reached by different paths, e.g. ``_jax.py``)."""
    frame, level = sys._getframe(1), 2
    while frame is not None and frame.f_code.co_filename.startswith(_PACKAGE):
        frame, level = frame.f_back, level + 1
    warnings.warn(message, category, stacklevel=level)


def shorten(text, limit: int = MAX_ECHO) -> str:
    """``text`` (a value as typed or its repr) cut to ``limit`` characters for a message."""
    text = " ".join(str(text).splitlines())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _number(x) -> str:
    """A number as Python writes it (never a numpy repr such as ``np.float64(1.0)``)."""
    return repr(x.item() if hasattr(x, "item") else x)


def describe(value) -> str:
    """A short description of ``value`` for a message: a scalar as Python writes it, an
    array by its shape and range, anything else its repr shortened (never over
    :data:`MAX_ECHO` characters, never a numpy repr)."""
    try:
        import numpy as np

        arr = np.asarray(value)
        if arr.ndim == 0:
            return shorten(_number(arr))
        if not np.issubdtype(arr.dtype, np.number):
            return shorten(repr(value))
        finite = arr[np.isfinite(arr)]
        if finite.size == 0:
            return f"array of shape {arr.shape} with no finite element"
        bad = arr.size - finite.size
        extra = f", {bad} not finite" if bad else ""
        return (f"array of shape {arr.shape} (min {_number(finite.min())}, max "
                f"{_number(finite.max())}{extra})")
    except Exception:  # pragma: no cover - describing must never fail
        return shorten(repr(value))


def check_finite(name: str, value, unit: str = "") -> None:
    """Raise :class:`SuspoptError` unless every element of ``value`` is a finite real."""
    import numpy as np

    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise SuspoptError(
            f"{name} = {describe(value)} is not a number; a finite real{unit} is "
            "required") from None
    if not np.all(np.isfinite(arr)):
        raise SuspoptError(
            f"{name} = {describe(arr)} is not finite; a finite real{unit} is required")


def check_positive(name: str, value, unit: str = "") -> None:
    """Raise :class:`SuspoptError` unless ``value`` is finite and > 0 everywhere."""
    import numpy as np

    check_finite(name, value, unit)
    arr = np.asarray(value, dtype=float)
    if arr.size == 0 or np.any(arr <= 0):
        got = "empty" if arr.size == 0 else describe(arr)
        raise SuspoptError(f"{name} = {got} is not allowed; it must be > 0{unit}")


def check_nonnegative(name: str, value, unit: str = "") -> None:
    """Raise :class:`SuspoptError` unless ``value`` is finite and >= 0 everywhere."""
    import numpy as np

    check_finite(name, value, unit)
    arr = np.asarray(value, dtype=float)
    if arr.size == 0 or np.any(arr < 0):
        got = "empty" if arr.size == 0 else describe(arr)
        raise SuspoptError(f"{name} = {got} is not allowed; it must be >= 0{unit}")
