"""Agreement study: time-domain simulation against the spectral method.

A long realisation of the report's Task 2 road (severity 10e-6, waviness 2.5)
driven at 80 km/h by the reference front corner is simulated exactly
(``so.simulate``: first-order hold, matrix exponential); the rms of sprung
acceleration, suspension travel and dynamic tyre force of the record, and the
Wk rms of the time-filtered acceleration (``iso2631.weighted_rms``), are
compared with the spectral values ``so.rms`` (default quadrature, 0.1-50 Hz).

Consistent bands: the profile holds only the wavenumbers of 0.1-50 Hz at the
study speed, Omega in [2 pi 0.1 / v, 2 pi 50 / v] rad/m (``band=`` of
``so.road_profile``), so the record's band is the spectral integral's band;
the sampling rate, 1 kHz, resolves it (and the Wk filter is checked to 1 % up
to 80 Hz there).  The profile is periodic, so it is driven twice and the second
lap (steady state, no start-up transient) is measured.

Statistical error: with the default exact amplitudes the record's mean square
is the band's Riemann sum for every seed (no sampling error: what is left is
the hold's sinc^2, stated beside each difference, images of the hold and the
1/T frequency grid).  A measured record is a
Gaussian process instead; its mean-square estimate over T has the relative
standard deviation eps = sqrt( integral G_f^2 df / T ) / integral G_f df
(G_f the one-sided PSD per Hz; Bendat & Piersol, the variance of a mean-square
estimate: 1 / sqrt(B_e T)), half of that for the rms.  The study checks that
formula against the spread of rms over seeds of Gaussian realisations
(``amplitudes="rayleigh"``).

Run ``python studies/time_vs_spectral.py`` (``--seconds``, ``--seeds``); it
prints a markdown table and writes ``studies/output/time_vs_spectral.png``.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from scipy import signal

import suspopt as so
from suspopt.metrics import iso2631 as iso2631

OUTPUTS = ("sprung_accel", "travel", "tyre_force")
UNITS = {"sprung_accel": "m/s^2", "travel": "m", "tyre_force": "N", "sprung_accel_Wk": "m/s^2"}
F_MIN, F_MAX = 0.1, 50.0


def lap(qc, road, speed, fs, seconds, seed, amplitudes):
    """Simulate two laps of one periodic profile; return the second lap's signals."""
    band = (2 * math.pi * F_MIN / speed, 2 * math.pi * F_MAX / speed)
    _, z = so.road_profile(road, speed * seconds, speed / fs, seed=seed, band=band,
                           amplitudes=amplitudes)
    n = z.size
    df = so.simulate(qc, np.arange(2 * n) * speed / fs, np.concatenate([z, z]), speed,
                     outputs=OUTPUTS)
    out = {name: df[name].to_numpy()[n:] for name in OUTPUTS}
    out["sprung_accel_Wk"] = iso2631.weighted_signal(df["sprung_accel"].to_numpy(), fs,
                                                     "Wk")[n:]
    out["road"] = z
    return out


def relative_sd_of_mean_square(qc, road, speed, seconds, name):
    """eps = sqrt(int G_f^2 df / T) / int G_f df from the model PSD (Gaussian record)."""
    f = np.geomspace(F_MIN, F_MAX, 20001)
    out, weighting = ("sprung_accel", "Wk") if name == "sprung_accel_Wk" else (name, None)
    g_f = 2 * math.pi * so.response_psd(qc, road, speed, out, f, weighting=weighting)  # per Hz
    return math.sqrt(np.trapezoid(g_f**2, f) / seconds) / np.trapezoid(g_f, f)


def hold_prediction(qc, road, speed, fs, name):
    """rms ratio - 1 expected from the first-order hold alone (the rest is images, 1/T grid).

    A sampled sine of frequency f held linearly has its fundamental scaled by
    sinc^2(f / fs) (no phase); every output but the tyre force sees only that.
    The tyre force c_t (z_r - z_u) + d_t (z_r' - z_u') uses the road samples
    themselves (z_r' as a central difference): its road part is not scaled.
    """
    grid = so.FrequencyGrid.default(F_MIN, F_MAX)
    f, w = grid.freq_hz, grid.weights
    out, weighting = ("sprung_accel", "Wk") if name == "sprung_accel_Wk" else (name, None)
    hold = np.sinc(f / fs) ** 2
    h = np.asarray(so.frequency_response(qc, f, out))
    if out == "tyre_force":
        road_part = qc.tyre_stiffness + 1j * qc.tyre_damping * np.sin(2 * np.pi * f / fs) * fs
        h_held = road_part - (road_part - h) * hold
    else:
        h_held = h * hold
    g_road = np.asarray(road.psd(2 * np.pi * f, speed))
    wk = 1.0 if weighting is None else np.abs(np.asarray(iso2631.weighting(weighting, f))) ** 2
    num = np.sum(np.abs(h_held) ** 2 * g_road * wk * w)
    den = np.sum(np.abs(h) ** 2 * g_road * wk * w)
    return math.sqrt(num / den) - 1


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=600.0, help="record length T [s]")
    ap.add_argument("--seeds", type=int, default=8, help="number of seeds of each kind")
    ap.add_argument("--fs", type=float, default=1000.0, help="sampling rate [Hz]")
    ap.add_argument("--out", default=str(Path(__file__).parent / "output"),
                    help="folder for the PNG")
    args = ap.parse_args(argv)

    qc = so.reference_car().corner("front")
    road = so.PowerLawRoad(severity=10e-6, waviness=2.5)
    speed = 80 / 3.6
    spectral = so.rms(qc, road, speed, OUTPUTS)
    spectral["sprung_accel_Wk"] = so.rms(qc, road, speed, "sprung_accel", weighting="Wk")
    names = list(spectral)

    exact = {k: [] for k in names}
    gauss = {k: [] for k in names}
    first = None
    for seed in range(args.seeds):
        for kind, store in (("exact", exact), ("rayleigh", gauss)):
            rec = lap(qc, road, speed, args.fs, args.seconds, seed, kind)
            if first is None:
                first = rec
            for k in names:
                store[k].append(float(np.sqrt(np.mean(rec[k] ** 2))))

    print(f"Time domain vs spectral, Task 2 road at 80 km/h, reference front corner; "
          f"T = {args.seconds:g} s at {args.fs:g} Hz, band {F_MIN:g}-{F_MAX:g} Hz, "
          f"{args.seeds} seeds of each kind\n")
    print("| output | spectral rms | time rms, exact amplitudes (mean) | difference | "
          "expected from the hold | time rms, Gaussian (mean +- sd over seeds) | "
          "predicted sd of the rms |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for k in names:
        s = spectral[k]
        e = np.mean(exact[k])
        g = np.array(gauss[k])
        eps = relative_sd_of_mean_square(qc, road, speed, args.seconds, k) / 2
        print(f"| {k} [{UNITS[k]}] | {s:.6g} | {e:.6g} (seed spread {np.ptp(exact[k]) / s:.1e})"
              f" | {e / s - 1:+.2e} | {hold_prediction(qc, road, speed, args.fs, k):+.2e}"
              f" | {g.mean():.5g} +- {g.std(ddof=1):.3g} "
              f"({g.std(ddof=1) / s:.2%}) | {eps:.2%} |")

    # PSDs: Welch of one record vs the model
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fs = args.fs
    nper = 2**15
    fig, axes = plt.subplots(2, 2, figsize=(11, 8), constrained_layout=True)
    f_model = np.geomspace(F_MIN, F_MAX, 800)
    panels = [
        ("road", "road profile z_r (temporal, at 80 km/h)", "PSD [m$^2$/Hz]"),
        ("sprung_accel", "sprung-mass acceleration", "PSD [(m/s$^2$)$^2$/Hz]"),
        ("travel", "suspension travel z_u - z_s", "PSD [m$^2$/Hz]"),
        ("tyre_force", "dynamic tyre force", "PSD [N$^2$/Hz]"),
    ]
    for ax, (k, title, ylabel) in zip(axes.flat, panels, strict=True):
        f, pxx = signal.welch(first[k], fs=fs, nperseg=nper)
        sel = (f >= F_MIN) & (f <= F_MAX)
        ax.loglog(f[sel], pxx[sel], color="tab:blue", lw=0.8, label="simulation (Welch)")
        if k == "road":
            model = 2 * math.pi * np.asarray(road.psd(2 * math.pi * f_model, speed))
        else:
            model = 2 * math.pi * so.response_psd(qc, road, speed, k, f_model)
        ax.loglog(f_model, model, color="k", lw=1.4, ls="--",
                  label="model G$_{zr}$" if k == "road" else "model |H|$^2$ G$_{zr}$")
        if k == "sprung_accel":
            f2, p2 = signal.welch(first["sprung_accel_Wk"], fs=fs, nperseg=nper)
            s2 = (f2 >= F_MIN) & (f2 <= F_MAX)
            ax.loglog(f2[s2], p2[s2], color="tab:orange", lw=0.8,
                      label="Wk-weighted, simulation + digital filter")
            ax.loglog(f_model, 2 * math.pi * so.response_psd(qc, road, speed, k, f_model,
                                                             weighting="Wk"),
                      color="tab:red", lw=1.4, ls=":", label="Wk-weighted, model")
        ax.set_title(title)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(ylabel)
        ax.set_xlim(F_MIN, F_MAX)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8, loc="lower left")
    fig.suptitle(f"Task 2 road (Phi = 10e-6, w = 2.5) at 80 km/h, reference front corner: "
                 f"{args.seconds:g} s record at {fs:g} Hz vs spectral model")
    fig.text(0.5, -0.01, f"Welch: Hann, {nper} samples ({nper / fs:.3g} s) per segment, "
             "50 % overlap; its lowest bins dip because the profile is empty below 0.1 Hz "
             "(window leakage at the band edge).", ha="center", fontsize=8)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    target = out / "time_vs_spectral.png"
    from suspopt.io.atomic import atomic_path

    with atomic_path(target) as tmp:
        fig.savefig(tmp, dpi=110, format="png", bbox_inches="tight")
    plt.close(fig)
    print(f"\nwrote {target}")


if __name__ == "__main__":
    main()
