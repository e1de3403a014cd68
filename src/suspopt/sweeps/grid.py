"""Whole design grids at once: the Cartesian product of QuarterCar axes x roads x speeds.

:func:`sweep` evaluates every combination of the given QuarterCar field
values (``spring_stiffness=``, ``damping=``, ``unsprung_mass=`` ...), roads and
speeds in one jitted, vectorised pass per fixed-size block of designs, and
returns a tidy :class:`pandas.DataFrame` (units in ``df.attrs["units"]``) or
streams it to a Parquet / CSV file (:func:`suspopt.io.tables.write_table`).

Blocks (the unit of work, locally and on a cluster: :mod:`suspopt.sweeps.blocks`)::

    plan = sweep_plan(qc, road, speed, ..., **axes)    # validated, everything precomputed
    plan.n_blocks                                      # fixed-size blocks of designs
    plan.block(i)                                      # DataFrame of block i's rows

A :class:`~suspopt.sweeps.blocks.SweepPlan` holds only numpy arrays, the roads,
the rule and plain values: it pickles, and nothing compiled travels with it.
``plan.block(i)`` is a pure function of the plan and ``i``; every block has
the same shapes (the last is padded, its extra rows dropped), so the kernel
compiles once per plan shape in each process.  :func:`sweep` runs the same
blocks locally (pipelined: block i + 1 is launched on the device before block
i is copied back) and concatenates or streams them; a distributed runner maps
``plan.block`` over ``range(plan.n_blocks)``.

How the work is organised (all of it follows from Eqs. 25-26 of the report)::

    E[y^2](design, road, v) = sum_i |H_y(j omega_i)|^2 |W(omega_i)|^2 G_zr(omega_i; v) w_i

* |H_y|^2 depends on the design only, and the road, weighting and quadrature
  weights on the frequency only.  Every |H_y|^2 is n(omega) N_y(x) /
  |Delta(j omega)|^2 with x = omega^2, a node factor n that involves only the
  tyre (c_t, d_t), and a numerator N_y of degree <= 2 in x with design-dependent
  coefficients a_j (:func:`~suspopt.models.quarter_car.gain_numerator`).  So a block
  of B designs costs one elementwise pass for 1 / |Delta|^2 (one division per
  design and node) and one matrix product ``(B x N) @ Q (N x K)`` giving the
  moments S_j (:func:`~suspopt.models.quarter_car.moment_columns`) for every output,
  weighting and road column at once; E[y^2] = sum_j a_j S_j
  (:func:`~suspopt.models.quarter_car.combine_moments`), as in
  :func:`suspopt.spectra.kernel.mean_squares`.  (When c_t or d_t is an axis, |H_y|^2
  from :func:`~suspopt.models.quarter_car.gain_squared` is used instead, one product
  per metric.)
* On a power-law road G_zr(omega; v) = v^(w-1) G_zr(omega; 1) (road.py), so
  the mean square at every speed is v^(w-1) times its value at 1 m/s: one
  column per road, whatever the number of speeds.  Other roads
  (:class:`~suspopt.roads.psd.TabulatedRoad`) get one column per speed.
* Designs are numbered in the product order of the axes (the first axis
  varies slowest); block i is the designs ``i B ... i B + B - 1``, computed on
  the device from ``i B`` and the axis vectors.
* Each block also flags the designs the rule cannot integrate
  (:func:`~suspopt.spectra.kernel.unresolved_designs`); their rows are computed by
  :func:`~suspopt.spectra.kernel.mean_square` instead (a rule refined at a sharp
  resonance, inf for an undamped corner, or a SuspoptError for a resonance
  outside the band), so a sweep row always equals :func:`~suspopt.spectra.kernel.rms`.

Rows are ordered design (axes in the order given, first slowest), then road
(mapping order), then speed (fastest).
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from .._jax import x64
from ..budget import check_memory
from ..errors import SuspoptError
from ..spectra.registry import entry_point, has_entry_point
from . import linear  # noqa: F401 - registers every LinearModel's sweep plan
from .blocks import (
    DEFAULT_OUTPUTS,
    MAX_BLOCK_BYTES,
    SweepPlan,
    check_axes,
    check_roads,
    metric_name,
)
from .summary import SweepSummary

__all__ = ["sweep", "sweep_plan", "any_sweep_plan", "SweepPlan", "SweepSummary", "DEFAULT_OUTPUTS",
           "metric_name", "check_axes", "check_roads", "MAX_BLOCK_BYTES"]


# --------------------------------------------------------------------------- public
@x64
def sweep(qc, road, speed, output=DEFAULT_OUTPUTS, weighting=None, grid=None,
          out=None, progress=True, chunk_size=None, speed_kmh=None, scheduler=None,
          layout="frame", **axes):
    """rms responses over the full Cartesian product of design axes, roads and speeds.

    Parameters
    ----------
    qc : QuarterCar, HalfCar or any LinearModel
        The base design (one design: scalar fields) [SI]; the fields named in
        ``axes`` are replaced by each of their values.  Any other model than the
        quarter car sweeps its own fields and outputs (:mod:`suspopt.sweeps.linear`,
        through the kernel the spectra registry gives its class; ``weighting`` one
        name or a mapping output -> name), with the same row order, columns and units.
    road : road or mapping of str -> road
        One road (no ``road`` column) or several by name (a ``road`` column,
        categorical, in mapping order).  Power-law roads use the exact speed
        scaling; other roads (:class:`~suspopt.roads.psd.TabulatedRoad`) are
        evaluated at every speed.
    speed : float or array_like
        Vehicle speed(s) v [m/s], 0 < v <= :data:`~suspopt.spectra.kernel.MAX_SPEED`.
    output : str or sequence of str
        Outputs (:data:`~suspopt.models.quarter_car.OUTPUTS`); default
        sprung_accel [m/s^2], tyre_force [N], travel [m].
    weighting : str, optional
        ISO 2631-1 weighting (e.g. "Wk"): adds the weighted sprung-mass
        acceleration column ``sprung_accel_wk_rms`` [m/s^2].
    grid : FrequencyGrid, optional
        Quadrature rule; default :meth:`FrequencyGrid.default` (256 nodes,
        0.1-50 Hz).  ``FrequencyGrid.uniform()`` is the report's rule.
    out : str or path, optional
        Stream the rows to this ``.parquet`` or ``.csv`` file block by block
        (bounded memory, written atomically by
        :func:`suspopt.io.tables.write_table`) and return a :class:`SweepSummary`
        instead of a DataFrame.
    progress : bool
        Show a tqdm progress bar (on stderr) when the sweep has several blocks.
    chunk_size : int, optional
        Designs per block (default: about 2 M design-frequency elements, at
        most 1 M rows; a sweep of up to 8 M elements runs as one block; a half
        car's largest array at most 4 M design-node-road-speed elements).
        Every block is held to :func:`suspopt.budget.block_budget` (the memory
        budget, at most :data:`MAX_BLOCK_BYTES`): an automatic size is cut to
        fit, an explicit ``chunk_size`` beyond it is refused.
    speed_kmh : array_like, optional
        The same speeds in km/h as a person typed them: adds a ``speed_kmh``
        column [km/h] after ``speed``.
    scheduler : dask.distributed.Client or str, optional
        Run the blocks on a dask.distributed cluster (:mod:`suspopt.sweeps.distributed`):
        a Client, a scheduler address ``"tcp://host:8786"`` or ``"local:N"`` (N
        local worker processes, closed afterwards).  With ``out=DIR`` the workers
        write a partitioned Parquet dataset (one file per block) and a
        :class:`SweepSummary` of the folder is returned; without ``out`` (a
        Client only) a lazy ``dask.dataframe.DataFrame``, one partition per
        block.  Rows and values equal the local sweep's, bit for bit.
    layout : {"frame", "dataset"}
        ``"frame"`` (default): the tidy DataFrame; ``"dataset"``: the same numbers as an
        ``xarray.Dataset`` with one dimension per axis, ``road`` (for a mapping) and
        ``speed`` [m/s] (a ``speed_kmh`` coordinate), one variable per metric, CF
        ``units`` and ``long_name`` on everything (:func:`suspopt.sweeps.labelled.to_dataset`;
        needs ``pip install "suspopt[xarray]"``).  In memory only: a sweep streamed
        with ``out=`` opens as the same Dataset with :func:`suspopt.open_sweep`.
    **axes : 1-D array_like
        QuarterCar field -> values, e.g. ``spring_stiffness=`` [N/m],
        ``damping=`` [Ns/m], ``sprung_mass=`` / ``unsprung_mass=`` [kg],
        ``tyre_stiffness=`` [N/m], ``tyre_damping=`` [Ns/m].

    Returns
    -------
    pandas.DataFrame, SweepSummary or dask.dataframe.DataFrame
        One row per combination: the axis columns, ``road`` (if a mapping was
        given), ``speed`` [m/s], ``speed_kmh`` (if given), then
        ``<output>_rms`` per output (and ``sprung_accel_wk_rms``); units in
        ``df.attrs["units"]``.  Rows run through the axes in the order given
        (first slowest), then roads, then speeds.  Each row equals
        :func:`~suspopt.spectra.kernel.rms` (inf for an undamped corner).

    Raises
    ------
    SuspoptError
        Unknown axis names, empty, non-finite or non-physical axis values or
        speeds, unknown outputs or weightings, a bad road or file name, a
        resonance outside the band; :class:`~suspopt.errors.ResourceLimitError`
        for a table in memory over the memory budget (stream it with ``out=``).

    Examples
    --------
    >>> import numpy as np, suspopt as so
    >>> qc = so.reference_car().corner("front")
    >>> df = so.sweep(qc, road=so.PowerLawRoad(10e-6, 2.5), speed=22.22,
    ...               spring_stiffness=np.linspace(15e3, 62e3, 6),
    ...               damping=np.arange(1000, 9001, 100))
    >>> df.shape
    (486, 6)
    """
    if layout != "frame":
        _check_layout(layout, out, scheduler)
    if out is not None and scheduler is None:
        from ..files.tables import check_table_target

        check_table_target(out)
    elif out is not None:  # a dataset folder: refused before any work if not ours to replace
        from ..files.atomic import check_target

        try:
            check_target(out, folder=True)
        except SuspoptError as exc:
            raise SuspoptError(f"out {exc}") from None
    plan = _plan_of(qc)(qc, road, speed, output, weighting, grid, chunk_size,
                                   speed_kmh, **axes)
    if scheduler is not None:
        from .distributed import run_sweep

        return run_sweep(plan, scheduler, out, progress)
    if out is None:
        n_cols = len(plan.columns)
        check_memory(plan.n_rows * 8 * n_cols + plan.block_bytes,
            f"a sweep of {plan.n_rows} rows x {n_cols} columns in memory",
            "stream it to a file with out=... (Parquet or CSV), or sweep fewer values")
    bar = None
    if progress and plan.n_blocks > 1:
        from tqdm.auto import tqdm

        bar = tqdm(total=plan.n_rows, unit="row", desc="sweep", leave=False)
    try:
        blocks = _run_blocks(plan, bar)
        if out is not None:
            return _stream(plan, blocks, Path(out))
        df = _to_frame(plan, blocks)
    finally:
        if bar is not None:
            bar.close()
    if layout == "dataset":
        from .labelled import to_dataset

        return to_dataset(df)
    return df


def _check_layout(layout, out, scheduler) -> None:
    """``layout="dataset"`` is for a sweep in memory (xarray installed), else SuspoptError."""
    from ..errors import SuspoptError
    from .labelled import LAYOUTS, require_xarray

    if not isinstance(layout, str) or layout not in LAYOUTS:
        raise SuspoptError(f"layout = {layout!r} must be one of {', '.join(LAYOUTS)}")
    if out is not None or scheduler is not None:
        raise SuspoptError('layout = "dataset" returns the sweep in memory; with out= or '
                           "scheduler= the rows go to a file: open it as a Dataset with "
                           "suspopt.open_sweep(path)")
    require_xarray()


def _plan_of(qc):
    """The plan builder the spectra registry gives the model's class (entry point
    ``sweep_plan``: the quarter car's in :mod:`suspopt.sweeps.blocks`, every LinearModel's
    in :mod:`suspopt.sweeps.linear`), else SuspoptError."""
    if not has_entry_point(qc, "sweep_plan"):
        raise SuspoptError(f"qc = {type(qc).__name__} cannot be swept; a QuarterCar, HalfCar "
                           "or so.LinearModel is required")
    return entry_point(qc, "sweep_plan", "qc")


def sweep_plan(model, road, speed, output=DEFAULT_OUTPUTS, weighting=None, grid=None,
               chunk_size=None, speed_kmh=None, **axes):
    """The validated plan of ``so.sweep(model, ...)`` with these arguments, for any model
    (``plan.block(i)`` for ``i`` in ``range(plan.n_blocks)`` gives its rows): ``so.sweep_plan``.
    """
    return _plan_of(model)(model, road, speed, output, weighting, grid, chunk_size,
                                      speed_kmh, **axes)


#: The name of earlier versions of :func:`sweep_plan`.
any_sweep_plan = sweep_plan


def _run_blocks(plan: SweepPlan, bar):
    """Yield (first design, designs, rms) per block, pipelined: block i + 1 is launched
    before block i is copied back (device and host work overlap)."""
    pending = plan.launch(0)
    for i in range(plan.n_blocks):
        nxt = plan.launch(i + 1) if i + 1 < plan.n_blocks else None
        first, count = plan.block_range(i)
        yield first, count, plan.finish(i, pending)
        if bar is not None:
            bar.update(count * plan.rows_per_design)
        pending = nxt


@functools.lru_cache(maxsize=64)
def _column_index(names: tuple):
    """pandas Index of column names, built once (building it costs ~40 us per call)."""
    import pandas as pd

    return pd.Index(list(names))


def _to_frame(plan: SweepPlan, blocks):
    import pandas as pd

    n_rows, per_design = plan.n_rows, plan.rows_per_design
    lengths = [v.size for v in plan.axis_values]
    speed_cols = ["speed"] + (["speed_kmh"] if plan.speed_kmh is not None else [])
    float_cols = list(plan.axis_names) + speed_cols + plan.metric_columns
    block = np.empty((len(float_cols), n_rows))  # pandas' own block layout: no copy later
    inner = n_rows
    for j, vals in enumerate(plan.axis_values):
        inner //= lengths[j]
        block[j].reshape(-1, lengths[j], inner)[:] = vals[None, :, None]
    n_ax = len(plan.axis_names)
    block[n_ax].reshape(-1, plan.speeds.size)[:] = plan.speeds
    if plan.speed_kmh is not None:
        block[n_ax + 1].reshape(-1, plan.speeds.size)[:] = plan.speed_kmh
    m0 = n_ax + len(speed_cols)
    for first, count, rms in blocks:
        sl = slice(first * per_design, (first + count) * per_design)
        block[m0:, sl] = rms.reshape(len(plan.metrics), -1)
    df = pd.DataFrame(block.T, columns=_column_index(tuple(float_cols)), copy=False)
    if plan.road_names is not None:
        names = plan.road_names
        codes = np.broadcast_to(np.repeat(np.arange(len(names), dtype=np.int8 if
                                len(names) < 127 else np.int32), plan.speeds.size),
                                (plan.n_designs, per_design)).reshape(-1)
        df.insert(n_ax, "road", pd.Categorical.from_codes(codes, categories=list(names)))
    df.attrs["units"] = plan.units
    return df


class _Minimum:
    """Running finite minimum of each metric column and the row where it is."""

    def __init__(self, plan: SweepPlan):
        self.plan = plan
        self.best = {m: (math.inf, None) for m in plan.metric_columns}

    def update(self, cols: dict) -> None:
        for m in self.best:
            finite = np.isfinite(cols[m])
            if not finite.any():
                continue
            k = int(np.argmin(np.where(finite, cols[m], math.inf)))
            if cols[m][k] < self.best[m][0]:
                row = {n: float(cols[n][k]) for n in self.plan.axis_names}
                if self.plan.road_names is not None:
                    row["road"] = self.plan.road_names[int(cols["road"][k])]
                row["speed"] = float(cols["speed"][k])
                self.best[m] = (float(cols[m][k]), row)

    def result(self) -> dict:
        return {m: {"value": v if row is not None else None, **(row or {})}
                for m, (v, row) in self.best.items()}


def _stream(plan: SweepPlan, blocks, path: Path) -> SweepSummary:
    import pandas as pd

    from ..files.tables import write_table

    minimum = _Minimum(plan)

    def tables():
        for first, count, rms in blocks:
            cols = plan.block_columns(first, count, rms)
            minimum.update(cols)
            if plan.road_names is not None:
                cols["road"] = pd.Categorical.from_codes(cols["road"],
                                                         categories=list(plan.road_names))
            yield {name: cols[name] for name in plan.columns}

    write_table(tables(), path, units=plan.units,
                dictionary_columns=[c for c in plan.columns if c not in plan.metric_columns])
    return SweepSummary(path=path, rows=plan.n_rows, columns=tuple(plan.columns),
                        chunks=plan.n_blocks, minimum=minimum.result(), grid=plan.grid.name)
