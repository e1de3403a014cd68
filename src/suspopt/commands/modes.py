"""``suspopt modes``: natural frequencies (the report's Table 1) and exact modes."""

from __future__ import annotations

from ..cli import add_common_arguments, load_vehicle

HELP = ("natural frequencies of the front and rear corners: the report's Eqs. 23-24 "
        "(Table 1) and the exact modes from the eigenvalues of A [Hz, -]")


def add_arguments(p):
    add_common_arguments(p)


def run(args):
    from ..quarter_car import modes, natural_frequencies

    car = load_vehicle(args)
    data = {"natural_frequencies": {}, "modes": {}}
    lines = ["Natural frequencies (report Eqs. 23-24) and exact modes (eigenvalues of A)",
             f"{'corner':<7}{'bounce Hz':>11}{'hop Hz':>10}   {'mode':<7}{'f_n Hz':>9}"
             f"{'f_d Hz':>9}{'zeta':>8}"]
    for axle in ("front", "rear"):
        qc = car.corner(axle)
        nf = natural_frequencies(qc)
        md = modes(qc)
        data["natural_frequencies"][axle] = nf
        data["modes"][axle] = md
        for k, mode in enumerate(("bounce", "hop")):
            head = (f"{axle:<7}{nf['bounce_hz']:>11.4f}{nf['hop_hz']:>10.4f}" if k == 0
                    else " " * 28)
            m = md[mode]
            lines.append(f"{head}   {mode:<7}{m['natural_hz']:>9.4f}{m['damped_hz']:>9.4f}"
                         f"{m['damping_ratio']:>8.3f}")
    return data, "\n".join(lines)
