"""Spectra: from H(j omega) to mean squares, on quadrature rules over frequency.

:mod:`.grid` (quadrature rules), :mod:`.kernel` (response PSDs, mean squares and
rms of the quarter car; the package's spectral entry points), :mod:`.polynomial`
(any model given by exact transfer polynomials with input delays, the half car's fast
path: :mod:`suspopt.models.closed_forms`), :mod:`.modal` (any
:class:`~suspopt.models.linear.LinearModel` in residue form), :mod:`.poles`,
:mod:`.resolution` and :mod:`.polynomial_resolution` (exact poles -> rules that resolve
them).
"""
