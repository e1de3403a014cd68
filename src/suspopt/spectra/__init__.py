"""Spectra: from H(j omega) to mean squares, on quadrature rules over frequency.

:mod:`.grid` (quadrature rules), :mod:`.kernel` (response PSDs, mean squares and
rms of the quarter car; the package's spectral entry points), :mod:`.half_car`
(the half car's fast path: exact transfer polynomials, wheelbase delay, seat),
:mod:`.modal` (any :class:`~suspopt.models.linear.LinearModel` in residue form),
:mod:`.poles` and :mod:`.half_car_resolution` (exact poles -> rules that resolve them).
"""
