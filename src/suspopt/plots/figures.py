"""Matplotlib figures of suspopt results (drawing only: no computation of their own).

Every function takes results that the numerical modules computed (arrays,
DataFrames, plan objects) and returns a :class:`matplotlib.figure.Figure`.
Figures are built with :class:`~matplotlib.figure.Figure` directly, not with
``pyplot``: nothing is shown, no global state (backend, rcParams, current
figure) is changed, and a figure is freed as soon as it is no longer
referenced.  In a notebook, display one by leaving it as the cell's value;
save it with ``fig.savefig("name.png", dpi=150)``.

Each function takes exactly what its docstring lists (arrays, DataFrames or
mappings with named columns, :class:`~suspopt.trips.SpeedPlan` objects, a
:class:`~suspopt.optimise.pareto.ParetoFront`) and nothing is guessed: an argument of
another kind, or without a column or key it needs, raises
:class:`~suspopt.errors.SuspoptError` naming the argument.

:mod:`suspopt.report` builds the reference study from these functions, so a
notebook user gets exactly the report's figures::

    import numpy as np, suspopt as so
    from suspopt import plots
    car = so.reference_car()
    f = np.geomspace(0.1, 50, 1000)
    H = {ax: so.frequency_response(car.corner(ax), f, "sprung_accel") for ax in ("front", "rear")}
    nf = {ax: so.natural_frequencies(car.corner(ax)) for ax in ("front", "rear")}
    fig = plots.transfer_function_figure(f, H, "sprung_accel", natural_frequencies=nf)
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from ..errors import SuspoptError
from .bars import grouped_hbars, hbar_panel
from .style import WIDTH, kilo_tick, plain_log_ticks, styled

__all__ = ["OUTPUT_LABELS", "transfer_function_figure", "response_psd_figure",
           "rms_vs_damping_figure", "optimal_damping_figure", "pareto_figure",
           "weighted_rms_vs_speed_figure", "speed_plans_figure", "codesign_figure"]

#: output name -> (what it is, its unit, the unit of its transfer function per m of road)
OUTPUT_LABELS = {
    "sprung_accel": ("sprung-mass acceleration", "m/s²", "(m/s²)/m"),
    "travel": ("suspension travel z_u − z_s", "m", "m/m"),
    "tyre_force": ("dynamic tyre force", "N", "N/m"),
    "sprung_disp": ("sprung-mass displacement", "m", "m/m"),
    "unsprung_disp": ("unsprung-mass displacement", "m", "m/m"),
}

_FIGSIZE = (WIDTH, 5.2)


def _figure(figsize=_FIGSIZE, **kwargs) -> Figure:
    return Figure(figsize=figsize, layout="constrained", **kwargs)


def _legend_below(fig, ax, ncols: int = 1, **kwargs) -> None:
    """The legend of ``ax`` below the panels (it covers no curve at the page's width)."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncols=ncols, **kwargs)


def _label(output: str):
    try:
        return OUTPUT_LABELS[output]
    except (KeyError, TypeError):
        raise SuspoptError(f"output = {output!r} has no label; known: "
                           f"{', '.join(OUTPUT_LABELS)}") from None


def _table(data, arg: str):
    """``data`` if it is a DataFrame, a Series or a mapping of column name -> values."""
    import pandas as pd

    if isinstance(data, pd.DataFrame | pd.Series | Mapping):
        return data
    raise SuspoptError(f"{arg} must be a pandas DataFrame (or Series) or a mapping of column "
                       f"name -> values, got {type(data).__name__}")


def _has(data, name: str, arg: str) -> bool:
    """Whether the table ``data`` (see :func:`_table`) has the column ``name``."""
    import pandas as pd

    data = _table(data, arg)
    return name in (data.columns if isinstance(data, pd.DataFrame) else data)


def _col(data, name: str, arg: str) -> np.ndarray:
    """Column ``name`` of the table ``data`` (argument ``arg``) as a float array."""
    if not _has(data, name, arg):
        raise SuspoptError(f"{arg} has no column {name!r}")
    try:
        return np.asarray(data[name], dtype=float)
    except (TypeError, ValueError):
        raise SuspoptError(f"{arg}[{name!r}] must hold numbers") from None


def _number(data, name: str, arg: str) -> float:
    """The one number ``data[name]`` of the record ``data`` (argument ``arg``)."""
    v = _col(data, name, arg)
    if v.ndim != 0:
        raise SuspoptError(f"{arg}[{name!r}] must be one number, got shape {v.shape}")
    return float(v)


def _mapping(obj, arg: str, what: str) -> Mapping:
    """``obj`` if it is a mapping (``what`` says of what), else a SuspoptError naming ``arg``."""
    if not isinstance(obj, Mapping):
        raise SuspoptError(f"{arg} must be a mapping {what}, got {type(obj).__name__}")
    return obj


def _record(obj, arg: str, required) -> Mapping:
    """``obj`` if it is a mapping with the ``required`` keys, else a SuspoptError."""
    _mapping(obj, arg, f"with {', '.join(required)}")
    missing = [k for k in required if k not in obj]
    if missing:
        raise SuspoptError(f"{arg} has no {missing[0]!r}; it needs {', '.join(required)}")
    return obj


def _plan_fields(plan, arg: str, required) -> Mapping:
    """A plan's fields: a SpeedPlan's ``to_dict()`` or a mapping with the ``required`` keys."""
    from ..trips import SpeedPlan

    if isinstance(plan, SpeedPlan):
        return plan.to_dict()
    if not isinstance(plan, Mapping):
        raise SuspoptError(f"{arg} must be a SpeedPlan or a mapping with "
                           f"{', '.join(required)}, got {type(plan).__name__}")
    return _record(plan, arg, required)


def _front_table(front, arg: str):
    """A front as a table: a ParetoFront's ``to_frame()``, or a DataFrame / mapping as is."""
    from ..optimise.pareto import ParetoFront

    return front.to_frame() if isinstance(front, ParetoFront) else _table(front, arg)


# ---------------------------------------------------------------------------------------------
@styled
def transfer_function_figure(f_hz, responses: Mapping, output: str,
                             natural_frequencies: Mapping | None = None,
                             title: str | None = None) -> Figure:
    """Magnitude of a transfer function in dB over log frequency (the report's Figs. 3-5).

    Parameters
    ----------
    f_hz : array_like
        Frequencies [Hz], shape (n,).
    responses : mapping label -> array
        H(j omega) (complex) or |H| per curve, e.g. ``{"front": H_f, "rear": H_r}``,
        each of shape (n,) [output unit per m of road displacement].
    output : str
        Output name (:data:`suspopt.models.quarter_car.OUTPUTS`), for the axis labels.
    natural_frequencies : mapping label -> {"bounce_hz", "hop_hz"}, optional
        Marked as vertical lines in the colour of the curve with the same label.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        Magnitude 20 log10 |H| [dB re 1 unit/m] against frequency [Hz].
    """
    what, _, tf_unit = _label(output)
    _mapping(responses, "responses", "label -> H array")
    f = np.asarray(f_hz, dtype=float)
    fig = _figure(figsize=(WIDTH, 6.2))
    ax = fig.add_subplot()
    styles = {"bounce_hz": ("--", "bounce"), "hop_hz": (":", "wheel hop")}
    for k, (label, h) in enumerate(responses.items()):
        color = f"C{k}"
        mag = np.abs(np.asarray(h))
        ax.semilogx(f, 20.0 * np.log10(mag), color=color, lw=1.8, label=f"{label}")
        nf = (natural_frequencies or {}).get(label)
        if nf:
            for key, (ls, name) in styles.items():
                if key in nf:
                    fr = float(nf[key])
                    ax.axvline(fr, color=color, ls=ls, lw=1.1,
                               label=f"{label} {name} {fr:.3f} Hz")
    ax.set_xlabel("frequency [Hz]")
    plain_log_ticks(ax.xaxis)
    ax.set_ylabel(f"|H| [dB re 1 {tf_unit}]")
    ax.set_xlim(f.min(), f.max())
    ax.grid(True, which="both", alpha=0.3)
    ax.set_title(title or f"Transfer function road displacement → {what}")
    _legend_below(fig, ax)
    return fig


@styled
def response_psd_figure(f_hz, psds: Mapping, rms: Mapping | None = None,
                        title: str | None = None, per: str = "Hz") -> Figure:
    """Response PSDs, one panel per output (stacked), rms in its title (the report's Fig. 6).

    Parameters
    ----------
    f_hz : array_like
        Frequencies [Hz], shape (n,).
    psds : mapping output name -> array
        One-sided response PSD G_y(omega) [unit^2/(rad/s)] of each output, shape (n,).
    rms : mapping output name -> float, optional
        rms value of each output [unit], shown in its panel title.
    title : str, optional
        Overall title (e.g. the road and speed).
    per : "Hz" or "rad/s"
        Plot the PSD per Hz, G_y(f) = 2 pi G_y(omega) (the same mean square over a Hz
        axis; Newland, An Introduction to Random Vibrations, 3rd ed., 1993, ch. 5), or
        as given, per rad/s.

    Returns
    -------
    matplotlib.figure.Figure
    """
    _mapping(psds, "psds", "output name -> PSD array")
    f = np.asarray(f_hz, dtype=float)
    if per not in ("Hz", "rad/s"):
        raise SuspoptError(f"per = {per!r}; allowed: 'Hz', 'rad/s'")
    scale = 2.0 * np.pi if per == "Hz" else 1.0
    n = len(psds)
    fig = _figure(figsize=(WIDTH, 3.9 * n + 0.6))
    for k, (output, g) in enumerate(psds.items()):
        what, unit, _ = _label(output)
        ax = fig.add_subplot(n, 1, k + 1)
        label = what
        if rms is not None and output in rms:  # in the title: a legend overran the panel
            label = f"{what}, rms = {float(rms[output]):#.4g} {unit}"
        ax.loglog(f, scale * np.asarray(g, dtype=float), color=f"C{k}", lw=1.6)
        ax.set_xlabel("frequency [Hz]")
        plain_log_ticks(ax.xaxis)
        sq = f"({unit})²" if "/" in unit else f"{unit}²"
        ax.set_ylabel(f"PSD [{sq}/Hz]" if per == "Hz" else f"PSD [{sq}/(rad/s)]")
        ax.set_xlim(f.min(), f.max())
        ax.grid(True, which="both", alpha=0.3)
        ax.set_title(f"({'abcdefgh'[k]}) {label}")
    if title:
        fig.suptitle(title)
    return fig


@styled
def rms_vs_damping_figure(damping, spring_stiffness, rms_values, output: str,
                          optimal_damping=None, title: str | None = None) -> Figure:
    """rms of one output against damping, one curve per spring stiffness (Figs. 7-8).

    Parameters
    ----------
    damping : array_like
        Damping values d_s [Ns/m], shape (n_d,).
    spring_stiffness : array_like
        Spring stiffnesses c_s [N/m], shape (n_s,).
    rms_values : array_like
        rms of ``output`` [its unit], shape (n_s, n_d).
    output : str
        Output name, for the axis labels.
    optimal_damping : array_like, optional
        Damping of each curve's minimum [Ns/m], shape (n_s,); marked on the curves.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    what, unit, _ = _label(output)
    d = np.asarray(damping, dtype=float)
    cs = np.asarray(spring_stiffness, dtype=float)
    y = np.asarray(rms_values, dtype=float)
    if y.shape != (cs.size, d.size):
        raise SuspoptError(f"rms_values has shape {y.shape}; expected (len(spring_stiffness), "
                           f"len(damping)) = {(cs.size, d.size)}")
    fig = _figure(figsize=(WIDTH, 6.0))
    ax = fig.add_subplot()
    for k, (c, row) in enumerate(zip(cs, y, strict=True)):
        ax.plot(d, row, color=f"C{k}", lw=1.6, label=f"c_s = {c:,.0f} N/m")
        if optimal_damping is not None:
            d_opt = float(np.asarray(optimal_damping, dtype=float)[k])
            ax.plot([d_opt], [np.interp(d_opt, d, row)], "o", color=f"C{k}", ms=5, mec="k",
                    mew=0.6)
    if optimal_damping is not None:
        ax.plot([], [], "o", color="0.6", mec="k", mew=0.6, label="minimum of each curve")
    ax.set_xlabel("damping d_s [Ns/m]")
    ax.set_ylabel(f"rms {what} [{unit}]")
    ax.set_xlim(d.min(), d.max())
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.set_title(title or f"rms {what} against damping, one curve per spring stiffness")
    _legend_below(fig, ax, ncols=2)
    return fig


@styled
def optimal_damping_figure(spring_stiffness, comfort_damping, grip_damping,
                           mean_damping=None, continuous=None,
                           title: str | None = None) -> Figure:
    """Optimal damping against spring stiffness (the report's Fig. 9).

    Parameters
    ----------
    spring_stiffness : array_like
        Stiffnesses of the grid study c_s [N/m], shape (n,).
    comfort_damping, grip_damping : array_like
        Damping minimising rms sprung-mass acceleration / rms tyre force on the
        grid [Ns/m], shape (n,).
    mean_damping : array_like, optional
        The report's compromise, the mean of the two [Ns/m] (scatter points).
    continuous : DataFrame or mapping column -> array, optional
        Continuous optima with columns ``spring_stiffness`` [N/m] and
        ``sprung_accel`` and/or ``tyre_force`` (optimal damping [Ns/m]); drawn as lines.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    cs = np.asarray(spring_stiffness, dtype=float)
    fig = _figure(figsize=(WIDTH, 6.2))
    ax = fig.add_subplot()
    ax.plot(cs, comfort_damping, "s-", color="C0", lw=1.2, ms=5,
            label="min rms acceleration (damping grid)")
    ax.plot(cs, grip_damping, "^-", color="C3", lw=1.2, ms=5,
            label="min rms tyre force (damping grid)")
    if continuous is not None:
        cc = _col(continuous, "spring_stiffness", "continuous")
        for key, color, name in (("sprung_accel", "C0", "acceleration"),
                                 ("tyre_force", "C3", "tyre force")):
            if not _has(continuous, key, "continuous"):
                continue
            vals = _col(continuous, key, "continuous")
            ax.plot(cc, vals, "--", color=color, lw=2.0, alpha=0.8,
                    label=f"min rms {name} (continuous optimum)")
    if mean_damping is not None:
        ax.scatter(cs, mean_damping, s=55, c="tab:green", edgecolors="k", zorder=3,
                   label="mean of the two grid optima (report)")
    ax.set_xlabel("spring stiffness c_s [N/m]")
    ax.set_ylabel("optimal damping d_s [Ns/m]")
    ax.grid(True, alpha=0.3)
    ax.set_title(title or "Optimal damping against spring stiffness")
    _legend_below(fig, ax)
    return fig


def _fronts(front) -> dict:
    """A single front or a mapping label -> front, as a dict label -> table."""
    if isinstance(front, Mapping) and not any(k in front for k in ("sprung_accel_rms",
                                                                      "tyre_force_rms")):
        return {label: _front_table(fr, f"front[{label!r}]") for label, fr in front.items()}
    return {"Pareto front": _front_table(front, "front")}


@styled
def pareto_figure(front, knee=None, points=None, cloud=None, reference=None,
                  title: str | None = None) -> Figure:
    """Comfort/grip Pareto front: rms tyre force against rms sprung-mass acceleration.

    Two panels: (a) the front among all evaluated designs, the marked designs and
    the vehicle's own setting; (b) a close-up of the front, coloured by the
    design field that varies most along it, with its knee.

    Parameters
    ----------
    front : ParetoFront, DataFrame or mapping column -> array, or mapping label -> front
        Non-dominated designs (a ParetoFront through its ``to_frame()``), columns
        ``sprung_accel_rms`` [m/s^2], ``tyre_force_rms`` [N] and (optional)
        ``spring_stiffness`` [N/m] and ``damping`` [Ns/m].
    knee : Series or mapping (or mapping label -> knee), optional
        The knee design: ``sprung_accel_rms`` and ``tyre_force_rms`` (and, for its
        label, ``spring_stiffness`` and ``damping``); marked with a star.
    points : DataFrame or mapping column -> array, optional
        Further designs to mark (e.g. the report's mean-optimal settings), columns
        ``sprung_accel_rms`` and ``tyre_force_rms``; labelled by ``spring_stiffness``
        and ``damping`` when it has both.
    cloud : DataFrame or mapping column -> array, optional
        All evaluated designs (grey dots) for context: ``sprung_accel_rms``, ``tyre_force_rms``.
    reference : Series or mapping, optional
        The vehicle's own setting: ``sprung_accel_rms`` and ``tyre_force_rms``, marked
        with a cross.

    Raises
    ------
    SuspoptError
        An argument of another kind, or without the columns it needs (naming it).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fronts = _fronts(front)
    knees = (knee if isinstance(knee, Mapping) and set(knee) <= set(fronts) and knee
             else {next(iter(fronts)): knee}) if knee is not None else {}
    fig = _figure(figsize=(WIDTH, 11.0))
    ax, axz = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2)
    if cloud is not None:
        ax.scatter(_col(cloud, "sprung_accel_rms", "cloud"),
                   _col(cloud, "tyre_force_rms", "cloud"), s=4,
                   c="0.75", label="grid designs", zorder=1)
    for j, (label, fr) in enumerate(fronts.items()):
        x, y = _col(fr, "sprung_accel_rms", "front"), _col(fr, "tyre_force_rms", "front")
        order = np.argsort(x)
        ax.plot(x[order], y[order], "-", color=f"C{j}", lw=3, zorder=3, label=label)
        axz.plot(x[order], y[order], "-", color=f"C{j}", lw=1.2, zorder=2, label=label)
        field, vals = None, None
        for name in ("damping", "spring_stiffness"):
            if not _has(fr, name, "front"):
                continue
            v = _col(fr, name, "front")
            spread = (v.max() - v.min()) / max(abs(v.mean()), 1e-300)
            if vals is None or spread > (vals.max() - vals.min()) / max(abs(vals.mean()),
                                                                        1e-300):
                field, vals = name, v
        if vals is not None and j == 0:
            sc = axz.scatter(x, y, c=vals, cmap="viridis", s=22, zorder=3)
            unit = "Ns/m" if field == "damping" else "N/m"
            sym = "d_s" if field == "damping" else "c_s"
            fig.colorbar(sc, ax=axz, label=f"{field.replace('_', ' ')} {sym} [{unit}]")
    span_x = [float(_col(fr, "sprung_accel_rms", "front").min()) for fr in fronts.values()]
    span_x += [float(_col(fr, "sprung_accel_rms", "front").max()) for fr in fronts.values()]
    span_y = [float(_col(fr, "tyre_force_rms", "front").min()) for fr in fronts.values()]
    span_y += [float(_col(fr, "tyre_force_rms", "front").max()) for fr in fronts.values()]
    if points is not None:
        px, py = _col(points, "sprung_accel_rms", "points"), _col(points, "tyre_force_rms",
                                                                   "points")
        for a in (ax, axz):
            a.scatter(px, py, s=55, c="tab:green", edgecolors="k", zorder=4,
                      label=f"report's mean-optimal settings 1-{px.size} (Table 2)")
        # numbered (the page's table lists them): a setting's name beside each point
        # overlapped its neighbours' (issue 19)
        for i, (xi, yi) in enumerate(zip(px, py, strict=True)):
            for a in (ax, axz):
                a.annotate(f"{i + 1}", (xi, yi), textcoords="offset points", xytext=(-7, 5),
                           ha="right", annotation_clip=True, zorder=7)
    if reference is not None:
        ax.plot([_number(reference, "sprung_accel_rms", "reference")],
                [_number(reference, "tyre_force_rms", "reference")], "X", color="k", ms=9, zorder=5,
                label="the vehicle's own setting")
    for label, kn in knees.items():
        if kn is None:
            continue
        kx, ky = _number(kn, "sprung_accel_rms", "knee"), _number(kn, "tyre_force_rms", "knee")
        text = "knee" + ("" if len(knees) == 1 else f" of {label}")
        if _has(kn, "spring_stiffness", "knee") and _has(kn, "damping", "knee"):
            text += (f" ({_number(kn, 'spring_stiffness', 'knee') / 1000:.1f} kN/m, "
                     f"{_number(kn, 'damping', 'knee'):.0f} Ns/m)")
        for a in (ax, axz):
            a.plot([kx], [ky], "*", color="tab:red", ms=15, mec="k", zorder=6, label=text)
    dx = (max(span_x) - min(span_x)) or 0.05 * max(span_x)
    dy = (max(span_y) - min(span_y)) or 0.05 * max(span_y)
    axz.set_xlim(min(span_x) - 0.12 * dx, max(span_x) + 0.12 * dx)
    axz.set_ylim(min(span_y) - 0.12 * dy, max(span_y) + 0.12 * dy)
    for a, t in ((ax, "(a) all designs"), (axz, "(b) close-up of the front")):
        a.set_xlabel("rms sprung-mass acceleration [m/s²]")
        a.set_ylabel("rms dynamic tyre force [N]")
        a.grid(True, alpha=0.3)
        a.set_title(t)
    handles = {}
    for a in (ax, axz):
        for h, lb in zip(*a.get_legend_handles_labels(), strict=True):
            handles.setdefault(lb, h)
    fig.legend(list(handles.values()), list(handles), loc="outside lower center")
    if title:
        fig.suptitle(title)
    return fig


@styled
def weighted_rms_vs_speed_figure(speeds_kmh, weighted_rms: Mapping, limit: float | None = 1.15,
                                 action: float | None = None, plans: Mapping | None = None,
                                 title: str | None = None) -> Figure:
    """Wk-weighted rms acceleration against speed, one curve per road type.

    Parameters
    ----------
    speeds_kmh : array_like
        Speeds [km/h], shape (n,).
    weighted_rms : mapping segment name -> array
        Weighted rms sprung-mass acceleration a_w [m/s^2] at each speed, shape (n,).
    limit : float, optional
        Exposure limit value to draw [m/s^2] (EU 2002/44/EC: 1.15 A(8)).
    action : float, optional
        Exposure action value to draw [m/s^2] (EU 2002/44/EC: 0.5 A(8)).
    plans : mapping plan label -> plan, optional
        Plans (:class:`~suspopt.trips.SpeedPlan` objects or mappings with
        ``speeds_kmh`` and ``segment_weighted_rms``, segment -> value) whose
        operating points are marked.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    _mapping(weighted_rms, "weighted_rms", "segment name -> a_w array")
    _mapping({} if plans is None else plans, "plans", "label -> plan")
    v = np.asarray(speeds_kmh, dtype=float)
    fig = _figure(figsize=(WIDTH, 6.4))
    ax = fig.add_subplot()
    names = list(weighted_rms)
    for k, name in enumerate(names):
        ax.plot(v, np.asarray(weighted_rms[name], dtype=float), color=f"C{k}", lw=1.8,
                label=f"{name}")
    if limit is not None:
        ax.axhline(limit, color="k", ls="--", lw=1.3,
                   label=f"exposure limit value {limit:g} m/s² (A(8))")
    if action is not None:
        ax.axhline(action, color="0.45", ls=":", lw=1.3,
                   label=f"exposure action value {action:g} m/s² (A(8))")
    markers = "osD^v<>"
    for j, (label, plan) in enumerate((plans or {}).items()):
        p = _plan_fields(plan, f"plans[{label!r}]", ("speeds_kmh", "segment_weighted_rms"))
        sp, aw = p["speeds_kmh"], p["segment_weighted_rms"]
        m, size = markers[j % len(markers)], max(11 - 3 * j, 5)
        for k, name in enumerate(names):
            if name in sp:
                ax.plot([sp[name]], [aw[name]], m, color=f"C{k}", mec="k", ms=size,
                        zorder=4 + j)
        ax.plot([], [], m, color="0.7", mec="k", ms=size, label=f"plan: {label}")
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("Wk-weighted rms acceleration a_w [m/s²]")
    ax.set_xlim(0, v.max() * 1.03)
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.set_title(title or "ISO 2631-1 weighted rms acceleration against speed per road type")
    _legend_below(fig, ax)
    return fig


@styled
def speed_plans_figure(plans: Mapping, exposure_limit: float | None = 1.15,
                       title: str | None = None, vdv_limit: float | None = 21.0) -> Figure:
    """Speed plans, panels stacked: speeds per segment, daily exposure A(8), trips per day
    and, where the plans carry it, the day's estimated VDV (horizontal bars).

    Parameters
    ----------
    plans : mapping label -> plan
        :class:`~suspopt.trips.SpeedPlan` objects, or mappings with ``speeds_kmh``
        (segment -> km/h), ``exposure_a8`` [m/s^2], ``trips_per_day`` and optionally
        ``vdv_estimate`` [m/s^1.75].  Labels should be short (they label the bars).
    exposure_limit : float, optional
        A(8) limit to draw [m/s^2].
    title : str, optional
    vdv_limit : float, optional
        VDV limit to draw [m/s^1.75] (EU 2002/44/EC: 21) in a panel of the plans'
        estimated VDV, drawn when every plan carries ``vdv_estimate``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    ps = {label: _plan_fields(p, f"plans[{label!r}]",
                              ("speeds_kmh", "exposure_a8", "trips_per_day"))
          for label, p in plans.items()}
    labels = list(ps)
    n = len(labels)
    segments = list(next(iter(ps.values()))["speeds_kmh"]) if ps else []
    with_vdv = bool(ps) and all(p.get("vdv_estimate") is not None for p in ps.values())
    small = 0.9 + 0.42 * n
    heights = [0.9 + 0.36 * n * max(len(segments), 1)] + [small] * (3 if with_vdv else 2)
    fig = _figure(figsize=(WIDTH, sum(heights) + 1.6 + 0.25 * n))
    gs = fig.add_gridspec(len(heights), 1, height_ratios=heights)
    ax1 = fig.add_subplot(gs[0])
    grouped_hbars(ax1, segments, labels, {lb: ps[lb]["speeds_kmh"] for lb in labels},
                   "{:.1f}")
    ax1.set_xlabel("speed [km/h]")
    ax1.set_ylabel("road type (segment)")
    ax1.set_xlim(0, max((max(p["speeds_kmh"].values()) for p in ps.values()), default=1) * 1.25)
    ax1.set_title("(a) speed per segment")
    ax1.grid(True, axis="x", alpha=0.3)
    a8 = [float(ps[label]["exposure_a8"]) for label in labels]
    hbar_panel(fig.add_subplot(gs[1]), labels, a8, "{:.3f}", "daily exposure A(8) [m/s²]",
                "(b) daily exposure A(8)", exposure_limit,
                None if exposure_limit is None else f"limit {exposure_limit:g} m/s²")
    hbar_panel(fig.add_subplot(gs[2]), labels,
                [float(ps[label]["trips_per_day"]) for label in labels], "{:.2f}",
                "trips per day [-]", "(c) trips per day")
    if with_vdv:
        hbar_panel(fig.add_subplot(gs[3]), labels,
                    [float(ps[label]["vdv_estimate"]) for label in labels], "{:.1f}",
                    "estimated VDV of the day [m/s^1.75]", "(d) estimated VDV",
                    vdv_limit, None if vdv_limit is None else f"limit {vdv_limit:g} m/s^1.75")
    handles, names = ax1.get_legend_handles_labels()
    for ax in fig.axes[1:]:
        for h, lb in zip(*ax.get_legend_handles_labels(), strict=True):
            if lb not in names:
                handles.append(h)
                names.append(lb)
    fig.legend(handles, names, loc="outside lower center", ncols=1, title="plan")
    if title:
        fig.suptitle(title)
    return fig


@styled
def codesign_figure(designs: Mapping, exposure_limit: float | None = 1.15,
                    bounds: Mapping | None = None, title: str | None = None) -> Figure:
    """Suspension + speed co-design against the vehicle's own suspension.

    Parameters
    ----------
    designs : mapping label -> mapping
        Each with ``spring_stiffness`` [N/m], ``damping`` [Ns/m], ``trips_per_day``
        [-] and ``speeds_kmh`` (segment -> km/h), optionally ``exposure_a8`` [m/s^2]
        (in the legend), e.g. :meth:`suspopt.report.Study.codesign_designs`.  Labels
        should be short (they label the bars).
    exposure_limit : float, optional
        A(8) limit [m/s^2] the plans were solved under (shown in panel (c)'s title).
    bounds : mapping, optional
        ``{"spring_stiffness": (lo, hi), "damping": (lo, hi)}``: the design box, drawn
        in panel (a).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        (a) the designs in the stiffness/damping plane, (b) trips per day,
        (c) the speed plans.
    """
    from matplotlib.patches import Rectangle

    _mapping(designs, "designs", "label -> design")
    for label, d in designs.items():
        _record(d, f"designs[{label!r}]",
                ("spring_stiffness", "damping", "trips_per_day", "speeds_kmh"))
    labels = list(designs)
    n = len(labels)
    segments = list(designs[labels[0]]["speeds_kmh"]) if labels else []
    heights = [3.4, 0.9 + 0.42 * n, 0.9 + 0.36 * n * max(len(segments), 1)]
    fig = _figure(figsize=(WIDTH, sum(heights) + 1.4 + 0.25 * n))
    gs = fig.add_gridspec(3, 1, height_ratios=heights)
    ax1 = fig.add_subplot(gs[0])
    if bounds is not None:
        (c0, c1), (d0, d1) = bounds["spring_stiffness"], bounds["damping"]
        ax1.add_patch(Rectangle((c0, d0), c1 - c0, d1 - d0, fill=False, ls="--", ec="0.5",
                                label="design box"))
    for j, label in enumerate(labels):
        d = designs[label]
        ax1.plot([float(d["spring_stiffness"])], [float(d["damping"])], "os^Dv"[j % 5],
                 color=f"C{j}", mec="k", ms=10, label=label, clip_on=False, zorder=3)
    from matplotlib.ticker import FuncFormatter

    ax1.xaxis.set_major_formatter(FuncFormatter(kilo_tick))
    ax1.set_xlabel("spring stiffness c_s [kN/m]")
    ax1.set_ylabel("damping d_s [Ns/m]")
    ax1.grid(True, alpha=0.3)
    ax1.margins(0.08)
    ax1.set_title("(a) suspension setting")

    hbar_panel(fig.add_subplot(gs[1]), labels,
                [float(designs[label]["trips_per_day"]) for label in labels], "{:.3f}",
                "trips per day [-]", "(b) trips per day")
    ax3 = fig.add_subplot(gs[2])
    grouped_hbars(ax3, segments, labels, {lb: designs[lb]["speeds_kmh"] for lb in labels},
                   "{:.0f}")
    ax3.set_xlabel("speed [km/h]")
    top = max((max(designs[lb]["speeds_kmh"].values()) for lb in labels), default=1)
    ax3.set_xlim(0, top * 1.25)
    ax3.set_title("(c) optimal speeds" + (f", A(8) ≤ {exposure_limit:g} m/s²"
                                          if exposure_limit is not None else ""))
    ax3.grid(True, axis="x", alpha=0.3)
    handles, names = ax1.get_legend_handles_labels()
    for label in labels:
        a8 = designs[label].get("exposure_a8")
        if a8 is not None:
            names[names.index(label)] = f"{label}: A(8) = {float(a8):.3f} m/s²"
    fig.legend(handles, names, loc="outside lower center", ncols=1)
    if title:
        fig.suptitle(title)
    return fig
