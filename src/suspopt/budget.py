"""Resource budget: estimate memory before allocating, refuse beyond a budget.

Large requests (a sweep held in memory, a dense scan, a long road profile, a
long measured record) are sized before anything is allocated.  Beyond the
budget they raise :class:`~suspopt.errors.ResourceLimitError` with a message that
says how much was asked, the budget, and what to do instead (stream with
``out=``, fewer points, a shorter record).

The default budget is 8 GiB, which leaves room on a 24 GiB machine for the
process's other arrays and JAX's working set.  Change it with the environment
variable ``SUSPOPT_MEMORY_BUDGET`` (bytes, or with a suffix K/M/G/T, e.g.
``16G``) or :func:`set_memory_budget` in Python.

One block of a sweep (the unit of work of :mod:`suspopt.sweeps.blocks`) is held
to :func:`block_budget`: the memory budget, at most :data:`MAX_BLOCK_BYTES`.

Work is bounded up front as well: a request whose work grows without bound in
one count (the points of a Pareto front) is refused beyond a stated limit by
:func:`check_work`, which names the count, its value and the limit.
"""

from __future__ import annotations

import os

from .errors import ResourceLimitError, SuspoptError

__all__ = ["DEFAULT_MEMORY_BUDGET", "memory_budget", "set_memory_budget", "check_memory",
           "format_bytes", "MAX_BLOCK_BYTES", "block_budget", "check_work"]

#: Default memory budget of one request [bytes] (8 GiB).
DEFAULT_MEMORY_BUDGET = 8 * 1024**3

#: Largest working set of one sweep block [bytes] (2 GiB; :func:`block_budget`).
MAX_BLOCK_BYTES = 2 * 1024**3

_SUFFIX = {"": 1, "K": 1024, "M": 1024**2, "G": 1024**3, "T": 1024**4}
_override: list[int] = []


def _parse(text: str) -> int:
    s = text.strip().upper().removesuffix("B").removesuffix("I")
    unit = s[-1:] if s[-1:] in _SUFFIX and s[-1:] else ""
    number = s[: len(s) - len(unit)]
    try:
        value = float(number) * _SUFFIX[unit]
    except ValueError:
        raise SuspoptError(
            f"SUSPOPT_MEMORY_BUDGET = {text!r} is not a size; give bytes or a number with "
            "K, M, G or T (e.g. 16G)") from None
    if not value > 0 or value == float("inf"):
        raise SuspoptError(f"SUSPOPT_MEMORY_BUDGET = {text!r} must be a finite size > 0")
    return int(value)


def memory_budget() -> int:
    """The memory budget of one request [bytes]: set_memory_budget, else the env, else 8 GiB."""
    if _override:
        return _override[-1]
    env = os.environ.get("SUSPOPT_MEMORY_BUDGET")
    return _parse(env) if env else DEFAULT_MEMORY_BUDGET


def set_memory_budget(nbytes: int | str | None) -> None:
    """Set the memory budget [bytes] (or a size such as ``"16G"``); None restores the default."""
    _override.clear()
    if nbytes is None:
        return
    value = _parse(nbytes) if isinstance(nbytes, str) else _parse(str(nbytes))
    _override.append(value)


def format_bytes(nbytes: float) -> str:
    """A size for people: ``'4.5 GiB'``."""
    for unit, factor in (("TiB", 1024**4), ("GiB", 1024**3), ("MiB", 1024**2), ("KiB", 1024)):
        if nbytes >= factor:
            return f"{nbytes / factor:.3g} {unit}"
    return f"{int(nbytes)} B"


def check_memory(nbytes: float, what: str, advice: str) -> None:
    """Raise :class:`ResourceLimitError` when ``nbytes`` exceeds the budget.

    Parameters
    ----------
    nbytes : float
        Estimated peak memory of the request [bytes].
    what : str
        The request, as the user made it (``"sweep of 1e8 rows in memory"``).
    advice : str
        What to do instead (``"stream it to a file with out=..."``).
    """
    budget = memory_budget()
    if nbytes > budget:
        raise ResourceLimitError(
            f"{what} needs about {format_bytes(nbytes)}, over the memory budget of "
            f"{format_bytes(budget)}; {advice} (or raise the budget with "
            "SUSPOPT_MEMORY_BUDGET / suspopt.budget.set_memory_budget)")


def block_budget() -> int:
    """Largest working set of one sweep block [bytes]: the memory budget, at most
    :data:`MAX_BLOCK_BYTES`."""
    return min(MAX_BLOCK_BYTES, memory_budget())


def check_work(name: str, count: int, limit: int, why: str, advice: str) -> None:
    """Raise :class:`ResourceLimitError` when the count ``name`` = ``count`` exceeds ``limit``.

    Parameters
    ----------
    name : str
        The argument, as the user gave it (``"n_points"``).
    count, limit : int
        Its value and the largest value allowed.
    why : str
        What one unit costs (``"each point is one constrained optimisation"``).
    advice : str
        What to do instead.
    """
    if count > limit:
        raise ResourceLimitError(f"{name} = {count} is over the work limit of {limit} ({why}); "
                                 f"{advice}")
