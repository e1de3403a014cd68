"""The report's sections: a title, the computed explanation (shown as one bullet a sentence),
a figure and a table each; :mod:`.findings` adds each one's finding and key numbers."""

from __future__ import annotations

import math

import numpy as np

from ..metrics.iso2631 import EXPOSURE_LIMIT_VALUE, VDV_LIMIT_VALUE
from ..units import KMH
from .band import band_text
from .definition import (
    AT_LIMIT,
    CODESIGN_FREE,
    CODESIGN_OWN,
    CODESIGN_TRAVEL,
    CORNERS,
    HAND_PLAN_TEXT,
    OPTIMISED_TYRE,
    TASK2_ROAD,
    TASK2_SPEED_KMH,
    TF_OUTPUTS,
    TYRE_RATIO_LIMIT,
)
from .render import BAND_SECTION, inline, proof_text, short_sci
from .tables import plan_summary

__all__ = ["sections", "proof_text", "BAND_SECTION"]


_NAMES = {"sprung_accel": "body acceleration", "travel": "suspension travel",
          "tyre_force": "dynamic tyre force"}


def _grip_text(design, own) -> str:
    """', with rms tyre force up to X of the static wheel load (own suspension: Y)'."""
    mine = max(design["segment_tyre_force_ratio"].values())
    theirs = max(own["segment_tyre_force_ratio"].values())
    return (f", with rms dynamic tyre force up to {mine:.2f} of the static wheel load "
            f"(own suspension: {theirs:.2f}; road holding "
            + ("worse" if mine > theirs * (1 + 1e-9) else "no worse") + ")")


def _edges(design, stiffness, damping) -> str:
    """' (on the lower stiffness bound, ...)' when a design sits on its search box."""
    hits = []
    for key, arr, name in (("spring_stiffness", stiffness, "stiffness"),
                           ("damping", damping, "damping")):
        v = float(design[key])
        if abs(v - arr.min()) <= 1e-6 * arr.min():
            hits.append(f"lower {name} bound")
        elif abs(v - arr.max()) <= 1e-6 * arr.max():
            hits.append(f"upper {name} bound")
    return f" (on the {' and '.join(hits)})" if hits else ""


def _dominated_count(front, points) -> int:
    """How many ``points`` some design of ``front`` beats in both objectives."""
    fx, fy = front["sprung_accel_rms"].to_numpy(), front["tyre_force_rms"].to_numpy()
    n = 0
    for x, y in zip(points["sprung_accel_rms"], points["tyre_force_rms"], strict=True):
        if np.any((fx <= x) & (fy <= y) & ((fx < x) | (fy < y))):
            n += 1
    return n


def _speeds_text(speeds: dict) -> str:
    return ", ".join(f"{inline(k)} {v:.1f}" for k, v in speeds.items())


# -- Task 1 -----------------------------------------------------------------------------------
def _modes_section(study) -> dict:
    nf, md = study.natural_frequencies, study.modes
    f, r = nf["front"], nf["rear"]
    return dict(
        key="modes", title="Natural frequencies and modes (Task 1.4, report Table 1)",
        text=(f"The front corner bounces at {f['bounce_hz']:.4f} Hz and hops at "
              f"{f['hop_hz']:.4f} Hz; the rear at {r['bounce_hz']:.4f} Hz and "
              f"{r['hop_hz']:.4f} Hz (uncoupled estimates, the report's Eqs. 23-24). The "
              f"exact modes from the eigenvalues of A put the front bounce at "
              f"{md['front']['bounce']['natural_hz']:.4f} Hz with damping ratio "
              f"{md['front']['bounce']['damping_ratio']:.3f} and the front wheel hop at "
              f"{md['front']['hop']['natural_hz']:.4f} Hz with damping ratio "
              f"{md['front']['hop']['damping_ratio']:.3f}."),
        table="natural_frequencies")


def _transfer_sections(study, figure_files) -> list[dict]:
    nf = study.natural_frequencies
    secs = []
    for k, output in enumerate(TF_OUTPUTS):
        parts = []
        for corner in CORNERS:
            h = np.abs(study.transfer_functions[output][corner])
            i = int(np.argmax(h))
            fpk = float(study.tf_f_hz[i])
            near = min(("bounce", "wheel hop"), key=lambda m, c=corner, f=fpk: abs(np.log(
                f / nf[c]["bounce_hz" if m == "bounce" else "hop_hz"])))
            parts.append(f"the {corner} corner's {'magnitude peaks ' if not parts else ''}at "
                         f"{fpk:.2f} Hz ({20 * np.log10(h[i]):.1f} "
                         f"dB, nearest its {near} frequency)")
        secs.append(dict(
            key=f"transfer_{output}",
            title=f"Transfer function to {_NAMES[output]} (report Fig. {3 + k})",
            text=(f"Magnitude in dB of the transfer function from road displacement to "
                  f"{_NAMES[output]}, front and rear corners; dashed and dotted lines mark the "
                  f"exact bounce and wheel-hop modes of Table 1 (eigenvalues of A, not the "
                  f"uncoupled estimates). {parts[0][0].upper()}"
                  f"{parts[0][1:]}, {parts[1]}."),
            figure=figure_files[f"fig{3 + k}_transfer_{output}"]))
    return secs


# -- Task 2 -----------------------------------------------------------------------------------
def _psd_section(study, figure_files) -> dict:
    ra, rt = study.task2_rms, study.task2_rms_report_grid
    return dict(
        key="psd", title="Response PSDs on the Task 2 road (report Fig. 6)",
        text=(f"At {TASK2_SPEED_KMH:g} km/h on the report's Task 2 road (Phi = "
              f"{short_sci(float(TASK2_ROAD.severity))}, w = {float(TASK2_ROAD.waviness):g}) "
              f"the front corner's rms body acceleration is "
              f"{ra['sprung_accel']:.4f} m/s² and its rms dynamic tyre force "
              f"{ra['tyre_force']:.1f} N (Gauss-Legendre rule; the report's Riemann rule "
              f"gives {rt['sprung_accel']:.4f} m/s² and {rt['tyre_force']:.1f} N); both "
              f"integrate over the report's band {band_text(study.band)}."),
        figure=figure_files["fig6_response_psd"])


def _damping_sections(study, figure_files) -> list[dict]:
    opt = study.optimal_damping
    i1 = int(np.argmin(np.abs(study.stiffness - study.vehicle.front.spring_stiffness)))
    secs = []
    for key, output, fig_no, what in (("comfort_damping_grid", "sprung_accel", 7,
                                       "body acceleration"),
                                      ("grip_damping_grid", "tyre_force", 8, "tyre force")):
        vals = study.grid_rms[output]
        lo, hi = float(vals.min()), float(vals.max())
        unit = "m/s²" if output == "sprung_accel" else "N"
        secs.append(dict(
            key=f"damping_{output}", title=f"rms {what} against damping (report Fig. {fig_no})",
            text=(f"One curve per spring stiffness ({study.stiffness.min():,.0f} to "
                  f"{study.stiffness.max():,.0f} N/m) over damping "
                  f"{study.damping.min():.0f}:{study.damping[1] - study.damping[0]:.0f}:"
                  f"{study.damping.max():.0f} Ns/m on the report's Riemann rule over "
                  f"{band_text(study.band)}; rms {what} "
                  f"ranges from {lo:.4g} to {hi:.4g} {unit}. At the car's own stiffness "
                  f"({study.stiffness[i1]:,.0f} N/m) the minimum lies at "
                  f"{opt[key].iloc[i1]:.0f} Ns/m."),
            figure=figure_files[f"fig{fig_no}_rms_{'accel' if fig_no == 7 else 'tyre_force'}"
                                f"_vs_damping"]))
    return secs


def _optimal_damping_section(study, figure_files) -> dict:
    opt = study.optimal_damping
    dev = float(np.max(np.abs(opt["comfort_damping_continuous"] - opt["comfort_damping_grid"])))
    dev2 = float(np.max(np.abs(opt["grip_damping_continuous"] - opt["grip_damping_grid"])))
    txt = (f"Damping that minimises rms body acceleration rises from "
           f"{opt['comfort_damping_grid'].iloc[0]:.0f} to "
           f"{opt['comfort_damping_grid'].iloc[-1]:.0f} Ns/m over the stiffness range; "
           f"damping that minimises rms tyre force from {opt['grip_damping_grid'].iloc[0]:.0f} "
           f"to {opt['grip_damping_grid'].iloc[-1]:.0f} Ns/m. The green points are the "
           f"report's compromise, the mean of the two grid optima (Table 2)."
           f" The continuous optimiser (dashed) differs from the 100 Ns/m grid by at "
           f"most {dev:.0f} Ns/m for comfort and {dev2:.0f} Ns/m for grip.")
    return dict(key="optimal_damping",
                title="Optimal damping against spring stiffness (report Table 2, Fig. 9)",
                text=txt, figure=figure_files["fig9_optimal_damping"], table="optimal_damping")


def _pareto_section(study, figure_files) -> dict:
    pf = study.pareto.to_frame()
    knee = study.pareto_knee
    txt = (f"{len(pf)} non-dominated designs trade rms body acceleration "
           f"{pf['sprung_accel_rms'].min():.4f}-{pf['sprung_accel_rms'].max():.4f} m/s² "
           f"against rms tyre force {pf['tyre_force_rms'].min():.1f}-"
           f"{pf['tyre_force_rms'].max():.1f} N."
           f" The knee is at c_s = {float(knee['spring_stiffness']):,.0f} "
           f"N/m, d_s = {float(knee['damping']):.0f} Ns/m "
           f"({float(knee['sprung_accel_rms']):.4f} m/s², "
           f"{float(knee['tyre_force_rms']):.1f} N; rms over {band_text(study.band)}).")
    cs_lo, cs_hi = pf["spring_stiffness"].min(), pf["spring_stiffness"].max()
    on_bound = cs_hi <= study.stiffness.min() * (1 + 1e-6)
    span = (f"stays at {cs_lo:,.0f} N/m" if cs_hi - cs_lo <= 1e-6 * cs_hi
            else f"runs {cs_lo:,.0f}-{cs_hi:,.0f} N/m")
    txt += (f" Along it the spring stiffness {span}"
            + (" (the softest spring allowed: a softer spring helps both comfort "
               "and grip)" if on_bound else "")
            + f" and the damping {pf['damping'].min():.0f}-{pf['damping'].max():.0f}"
            f" Ns/m; the price is suspension travel, {1000 * pf['travel_rms'].min():.1f}"
            f"-{1000 * pf['travel_rms'].max():.1f} mm rms against "
            f"{1000 * study.reference_point['travel_rms']:.1f} mm for the car's own "
            "setting (neither objective sees the bump stops).")
    dom = _dominated_count(pf, study.mean_optimal_points)
    txt += (f" Of the report's {len(study.mean_optimal_points)} mean-optimal settings, "
            f"{dom} lie off the front (another design is better in both).")
    return dict(key="pareto", title="Comfort / grip Pareto front", text=txt,
                figure=figure_files["pareto_front"], table="pareto_front")


# -- Task 3 -----------------------------------------------------------------------------------
def _speed_section(study, figure_files) -> dict:
    ref = plan_summary(study.reference_plan)
    worst = max(study.route.segments, key=lambda s: study.speed_curves[s.name][-1])
    return dict(
        key="speed", title="Weighted rms acceleration against speed (Task 3)",
        text=(f"Wk-weighted rms body acceleration per road type against speed. At its limit "
              f"of {worst.speed_limit / KMH:.0f} km/h the {inline(worst.name)} segment reaches "
              f"{ref['segment_weighted_rms'][worst.name]:.3f} m/s² (rms over "
              f"{band_text(study.band)}), against the exposure "
              f"limit value {EXPOSURE_LIMIT_VALUE:g} m/s² (an A(8) limit: the day's average "
              f"matters, not each segment)."),
        figure=figure_files["weighted_rms_vs_speed"])


def _optimised_text(study, hand) -> str:
    op = plan_summary(study.optimised_plan)
    txt = (f" The optimised plan ({_speeds_text(op['speeds_kmh'])} km/h) drives "
           f"{op['trips_per_day']:.2f} trips per day at A(8) = {op['exposure_a8']:.4f} m/s²")
    best_hand = max(hand.items(), key=lambda kv: kv[1]["trips_per_day"], default=None)
    if best_hand is not None:
        gain = op["trips_per_day"] - best_hand[1]["trips_per_day"]
        which = best_hand[0].replace("report", "the report's")
        txt += (f", {gain:.2f} more than {which} "
                f"({100 * gain / best_hand[1]['trips_per_day']:+.1f} %)")
    cert = study.optimised_plan.certificate
    if cert:
        txt += f"; it is {proof_text(cert)}"
    txt += "."
    over = op["vdv_estimate"] > VDV_LIMIT_VALUE
    txt += (f" The A(8) limit is the criterion optimised; by the directive's other "
            f"measure the plan's estimated VDV (1.4 a_w T^(1/4), fourth-power dose) "
            f"is {op['vdv_estimate']:.1f} m/s^1.75, "
            + ("above" if over else "within")
            + f" the {VDV_LIMIT_VALUE:g} m/s^1.75 VDV limit value"
            + (": a short stretch driven fast at a high a_w is cheap in A(8) (a "
               "second power) but not in VDV (a fourth power)." if over else "."))
    return txt


def _plans_section(study, figure_files) -> dict:
    ref = plan_summary(study.reference_plan)
    txt = (f"With every segment at its speed limit the car drives "
           f"{ref['trips_per_day']:.2f} trips per day at A(8) = {ref['exposure_a8']:.4f} m/s²"
           f" ({'above' if ref['exposure_a8'] > EXPOSURE_LIMIT_VALUE else 'within'} the "
           f"{EXPOSURE_LIMIT_VALUE:g} m/s² limit; the report's Eq. 27).")
    hand = {k: plan_summary(v) for k, v in study.plans.items() if k != AT_LIMIT}
    for label, p in hand.items():
        desc = HAND_PLAN_TEXT.get(label, label)
        txt += (f" {desc[0].upper() + desc[1:]} drives {p['trips_per_day']:.2f} trips at "
                f"A(8) = {p['exposure_a8']:.3f} m/s².")
    txt += _optimised_text(study, hand)
    vp = plan_summary(study.vdv_plan)
    txt += (f" Optimised under both of the directive's daily limits (A(8) <= "
            f"{EXPOSURE_LIMIT_VALUE:g} m/s² and eVDV <= {VDV_LIMIT_VALUE:g} m/s^1.75), the "
            f"plan is {_speeds_text(vp['speeds_kmh'])} km/h: {vp['trips_per_day']:.2f} trips "
            f"per day at A(8) = {vp['exposure_a8']:.3f} m/s² and eVDV = "
            f"{vp['vdv_estimate']:.1f} m/s^1.75; it is {proof_text(study.vdv_plan.certificate)}.")
    txt += (f" Every a_w, A(8) and eVDV here is over {band_text(study.band)}; "
            f"'{BAND_SECTION}' shows them over the whole axis.")
    return dict(key="plans", title="Speed plans (report Tables 3-5 and the optimiser)", text=txt,
                figure=figure_files["speed_plans"], table="speed_plans")


def _codesign_section(study, figure_files) -> dict:
    title = "Suspension + speed co-design"
    d = study.codesign_designs()
    own = d[CODESIGN_OWN]
    if not study.codesign:  # the route has a road the co-design cannot plan
        return dict(key="codesign", title=title, text=(
            "Not solved on this route: the co-design's inner speed plan is the convex "
            "program, which needs power-law roads with waviness w >= 2 on every segment "
            "(a measured, tabulated road is not one). With its own front suspension "
            f"({own['spring_stiffness']:,.0f} N/m, {own['damping']:.0f} Ns/m) and "
            f"optimised speeds the car drives {own['trips_per_day']:.3f} trips per day."))
    txt = (f"All rms values over {band_text(study.band)}. "
           f"With its own front suspension ({own['spring_stiffness']:,.0f} N/m, "
           f"{own['damping']:.0f} Ns/m) and optimised speeds the car drives "
           f"{own['trips_per_day']:.3f} trips per day.")
    free = d[CODESIGN_FREE]
    edge = _edges(free, study.stiffness, study.damping)
    txt += (f" Choosing the suspension with the speeds (within "
            f"{study.stiffness.min():,.0f}-{study.stiffness.max():,.0f} N/m and "
            f"{study.damping.min():.0f}-{study.damping.max():.0f} Ns/m) gives "
            f"c_s = {free['spring_stiffness']:,.0f} N/m, d_s = {free['damping']:.0f} "
            f"Ns/m{edge} and {free['trips_per_day']:.3f} trips per day at A(8) = "
            f"{free['exposure_a8']:.3f} m/s²; its worst segment needs "
            f"{1000 * max(free['segment_travel_rms'].values()):.1f} mm rms travel"
            + _grip_text(free, own) + ".")
    lim = d[CODESIGN_TRAVEL]
    edge = _edges(lim, study.stiffness, study.damping)
    txt += (f" Allowing no more rms travel than the car's own suspension needs on its "
            f"worst segment ({1000 * study.codesign_travel_limit:.1f} mm) gives "
            f"c_s = {lim['spring_stiffness']:,.0f} N/m, d_s = {lim['damping']:.0f} "
            f"Ns/m{edge} and {lim['trips_per_day']:.3f} trips per day "
            f"({lim['trips_per_day'] - own['trips_per_day']:+.3f} against the own "
            "suspension)" + _grip_text(lim, own) + ".")
    return dict(key="codesign", title=title, text=txt, figure=figure_files["codesign"],
                table="codesign")


def _listing(rows, fmt) -> str:
    """'A(8) of optimised 0.0061 %, ...' for the rows of the band table."""
    return ", ".join(f"{r.quantity} of {inline(r.plan)} {fmt(r)}" for r in rows)


def _band_section(study) -> dict:
    df = study.band_tail
    band = band_text(study.band)
    txt = (f"Every rms of this report is a mean-square integral over the report's band {band} "
           "(the default for reproduction); the response PSDs of a power-law road do not "
           "vanish at its edges. The table evaluates each limited quantity of each optimised "
           "plan by the model over the band and over the whole frequency axis "
           "(FrequencyGrid.default(0, math.inf); the same speeds and trips per day).")
    rows = list(df.itertuples(index=False))
    binds = [r for r in rows if not math.isfinite(r.tail_share_of_margin)]
    slack = [r for r in rows if math.isfinite(r.tail_share_of_margin)]
    if binds:
        txt += (" Where a limit binds in the band (no margin), the whole axis puts the plan "
                "over it: " + _listing(binds, lambda r: f"by {r.whole_axis_excess_pct:.2g} %")
                + ".")
    tyre = [r for r in binds if r.plan == OPTIMISED_TYRE and r.limit == "tyre_force_ratio_limit"]
    if tyre:
        txt += (f" So the tyre-force ratio limit {TYRE_RATIO_LIMIT:g} really admits "
                f"{tyre[0].whole_axis_value:.3f} of the static wheel load.")
    if slack:
        over = [r for r in slack if not r.meets_limit_whole_axis]
        txt += (" Where the band leaves a margin, the tail takes "
                + _listing(slack, lambda r: f"{100 * r.tail_share_of_margin:.2g} %")
                + " of it; " + ("every one of these limits still holds over the whole axis."
                                if not over else
                                f"{len(over)} of them no longer hold over the whole axis."))
    return dict(key="band", title=BAND_SECTION, text=txt, table="band_tail")


def sections(study, figure_files: dict, table_files: dict) -> list[dict]:
    """Report sections in order: dicts of title, text (computed numbers), figure file, table.

    ``figure_files`` maps figure name -> file name; ``table_files`` table name -> file name.
    """
    from .findings import add_findings, inputs_section
    from .model_prose import half_car_sections
    from .roll_prose import roll_sections

    del table_files  # the pages link the tables themselves
    return add_findings(study, [
            inputs_section(study), _modes_section(study), *_transfer_sections(study, figure_files),
            _psd_section(study, figure_files), *_damping_sections(study, figure_files),
            _optimal_damping_section(study, figure_files),
            _pareto_section(study, figure_files), _speed_section(study, figure_files),
            _plans_section(study, figure_files), _codesign_section(study, figure_files),
            _band_section(study), *half_car_sections(study, figure_files),
            *roll_sections(study, figure_files)])
