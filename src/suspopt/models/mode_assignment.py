"""Eigenvalues of a model's state matrix assigned to its named directions (coordinates).

Each underdamped pair (one eigenvalue of the upper half plane) goes to the direction with
the largest share of its eigenvector, one pair per direction, by maximising the summed
shares (scipy's ``linear_sum_assignment``, the Hungarian method); a direction left
without a pair takes two real (overdamped) eigenvalues lambda_1, lambda_2, with
omega_n = sqrt(lambda_1 lambda_2) and zeta = -(lambda_1 + lambda_2) / (2 omega_n) (the
roots of s^2 + 2 zeta omega_n s + omega_n^2).
"""

from __future__ import annotations

import numpy as np

__all__ = ["assign_modes"]


def assign_modes(lam, shares, count: int) -> np.ndarray:
    """(count, 4): natural frequency [rad/s], damped frequency [rad/s], damping ratio [-]
    and share [-] per direction; NaN for a direction no eigenvalue is assigned to.

    ``lam`` (2n,) eigenvalues of the state matrix [rad/s]; ``shares`` (2n, count) each
    eigenvector's share of each direction.
    """
    from scipy.optimize import linear_sum_assignment  # ~0.4 s of import: on first use

    tol = 1e-9 * np.abs(lam)
    upper = np.flatnonzero(lam.imag > tol)
    real = np.flatnonzero(np.abs(lam.imag) <= tol)
    out = np.full((count, 4), np.nan)
    rows, cols = linear_sum_assignment(-shares[upper])
    for r, c in zip(rows, cols, strict=True):
        ev = lam[upper[r]]
        out[c] = (abs(ev), ev.imag, -ev.real / abs(ev), shares[upper[r], c])
    left = [c for c in range(count) if c not in set(cols)]
    if left and len(real) >= 2 * len(left):
        slots = np.repeat(left, 2)
        rr, cc = linear_sum_assignment(-shares[real][:, slots])
        for c in left:
            ev = lam[real[rr[slots[cc] == c]]].real
            wn = np.sqrt(ev[0] * ev[1])
            out[c] = (wn, 0.0, -(ev[0] + ev[1]) / (2 * wn),
                      shares[real[rr[slots[cc] == c]], c].mean())
    return out
