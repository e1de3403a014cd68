"""Road-profile spectra: power-law roads and the ISO 8608 classes.

The reference report (its Listing 2, l. 23; compendium Eq. 5.29) uses the
temporal road-displacement PSD at speed v [m/s]::

    G_zr(omega) = v^(w - 1) * Phi * omega^(-w)           [m^2 / (rad/s)]

which is the spatial PSD Phi(Omega) = Phi * Omega^(-w) [m^2 / (rad/m)] over the
angular spatial frequency Omega = omega / v [rad/m], divided by v.  Both are
one-sided: the profile variance is the integral over (0, inf).

ISO 8608:2016 states a class by the geometric mean G_d(n0) of its band of
displacement PSD at n0 = 0.1 cycle/m, with G_d(n) = G_d(n0) (n / n0)^(-w),
w = 2, n [cycle/m], G_d [m^2/(cycle/m)] = [m^3].  Since Omega = 2 pi n and the
variance in a band is the same in either variable (Phi dOmega = G_d dn)::

    Phi(Omega) = G_d(Omega / 2 pi) / (2 pi)
    => severity Phi = G_d(n0) * (2 pi n0)^w / (2 pi),  waviness = w.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ._jax import is_tracer, jax, jnp, register_pytree
from .errors import SuspoptError, check_positive

__all__ = ["PowerLawRoad", "iso8608_road", "ISO8608_CLASSES", "ISO8608_N0"]

#: ISO 8608 reference spatial frequency n0 [cycle/m].
ISO8608_N0 = 0.1

#: ISO 8608 (Table 1/Annex) geometric-mean G_d(n0) per class [m^3] (= 1e-6 * 16 * 4^k).
ISO8608_CLASSES = {c: 16e-6 * 4.0**k for k, c in enumerate("ABCDEFGH")}


@dataclasses.dataclass(frozen=True)
class PowerLawRoad:
    """A road with spatial PSD Phi(Omega) = severity * Omega^(-waviness).

    Parameters
    ----------
    severity : float or array
        Phi [m^2/(rad/m) at Omega = 1 rad/m, i.e. m^(2-w) rad^(w-1)]; > 0.
    waviness : float or array
        w [-]; > 0 (ISO 8608 uses 2).

    Notes
    -----
    The temporal PSD at speed v is ``psd(omega, v) = v^(w-1) Phi omega^(-w)``
    (compendium Eq. 5.29, the report's Listing 2).  Because of that factor the
    mean square of any linear response is exactly v^(w-1) times its value at
    1 m/s (:attr:`speed_exponent`).
    """

    severity: Any
    waviness: Any

    def __post_init__(self):
        for name in ("severity", "waviness"):
            v = getattr(self, name)
            if is_tracer(v) or isinstance(v, jax.Array):
                continue
            check_positive(f"road {name}", v)
            arr = np.asarray(v, dtype=np.float64)
            object.__setattr__(self, name, arr if arr.ndim else np.float64(arr))

    #: Power-law roads admit the exact speed scaling of the mean square.
    is_power_law = True

    @property
    def speed_exponent(self):
        """Exponent e with mean square(v) = v^e * mean square(1 m/s): e = w - 1."""
        return self.waviness - 1.0

    def spatial_psd(self, wavenumber):
        """Spatial PSD Phi(Omega) = Phi Omega^(-w) [m^2/(rad/m)], Omega [rad/m]."""
        return self.severity * jnp.asarray(wavenumber) ** (-self.waviness)

    def psd(self, omega, speed):
        """Temporal PSD G_zr(omega) = v^(w-1) Phi omega^(-w) [m^2/(rad/s)].

        Parameters
        ----------
        omega : array_like
            Angular frequency [rad/s], > 0.
        speed : float or array_like
            Vehicle speed v [m/s], > 0 (broadcasts with ``omega``).
        """
        w = self.waviness
        return jnp.asarray(speed) ** (w - 1.0) * self.severity * jnp.asarray(omega) ** (-w)

    def variance(self, n_min: float, n_max: float) -> float:
        """Profile variance in the spatial band [n_min, n_max] [cycle/m] → [m^2].

        Closed form of the integral of Phi Omega^(-w) dOmega over [2 pi n_min, 2 pi n_max].
        """
        check_positive("n_min", n_min, " [cycle/m]")
        check_positive("n_max", n_max, " [cycle/m]")
        w, phi = float(self.waviness), float(self.severity)
        lo, hi = 2 * math.pi * n_min, 2 * math.pi * n_max
        if abs(w - 1.0) < 1e-12:
            return phi * math.log(hi / lo)
        return phi * (lo ** (1 - w) - hi ** (1 - w)) / (w - 1)

    def describe(self) -> str:
        """Short human-readable description."""
        return f"power-law road (severity {float(self.severity):.4g}, waviness " \
               f"{float(self.waviness):.4g})"


register_pytree(PowerLawRoad, ("severity", "waviness"))


def iso8608_road(road_class: str) -> PowerLawRoad:
    """ISO 8608 road class "A" … "H" as a :class:`PowerLawRoad` (geometric mean of the class).

    severity = G_d(n0) (2 pi n0)^w / (2 pi), waviness w = 2, n0 = 0.1 cycle/m
    (ISO 8608:2016, Clause 5 and Table 1; conversion in the module docstring).

    Parameters
    ----------
    road_class : str
        "A" (very good) … "H" (very poor).

    Returns
    -------
    PowerLawRoad
    """
    key = str(road_class).strip().upper()
    if key not in ISO8608_CLASSES:
        raise SuspoptError(f"ISO 8608 road class {road_class!r} is not known; allowed: "
                           f"{', '.join(ISO8608_CLASSES)}")
    w = 2.0
    severity = ISO8608_CLASSES[key] * (2 * math.pi * ISO8608_N0) ** w / (2 * math.pi)
    return PowerLawRoad(severity=severity, waviness=w)
