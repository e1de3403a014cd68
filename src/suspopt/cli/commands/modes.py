"""``suspopt modes``: natural frequencies (the report's Table 1) and exact modes."""

from __future__ import annotations

from ..app import add_common_arguments, load_vehicle, vehicle_full_car, vehicle_model

HELP = ("natural frequencies of the front and rear corners: the report's Eqs. 23-24 "
        "(Table 1) and the exact modes from the eigenvalues of A [Hz, -]; with --model "
        "half-car (or a vehicle file giving pitch_inertia or a [vehicle.seat] table) the "
        "half car's heave, pitch, wheel-hop and seat modes; with --model full-car the full "
        "car's heave, pitch, roll, axle hop and tramp and seat modes")
EXAMPLE = ("suspopt modes\n  suspopt modes --model half-car --json\n  suspopt modes --model "
           "full-car --roll-inertia 550 --front-track 1.5 --rear-track 1.5")


def add_arguments(p):
    add_common_arguments(p)


def run(args):
    car = load_vehicle(args)
    if vehicle_model(args, car) == "full-car":
        return full_car_modes_report(vehicle_full_car(args, car), car.pitch_inertia is not None)
    if vehicle_model(args, car) == "half-car":
        return half_car_modes_report(car)
    return quarter_car_modes_report(car)


def half_car_modes_report(car):
    """(data, text) of the half car's modes
    (:func:`~suspopt.models.half_car_modes.half_car_modes`)."""
    from ...models.half_car_modes import half_car_modes

    hc = car.half_car()
    modes = half_car_modes(hc)
    seat = car.seat
    seat_data = None if seat is None else {
        "mass": seat.mass, "stiffness": seat.stiffness, "damping": seat.damping,
        "position": seat.position, "height": seat.height,
        "natural_hz": None if seat.rigid else seat.natural_frequency}
    data = {"model": "half-car", "pitch_inertia": float(hc.pitch_inertia),
            "dynamic_index": float(hc.dynamic_index),
            "pitch_inertia_given": car.pitch_inertia is not None,
            "seat": seat_data, "modes": modes}
    if seat is None:
        seat_text = "no seat"
    elif seat.rigid:
        seat_text = f"rigid seat {seat.mass:g} kg at x = {seat.position:g} m"
    else:
        seat_text = (f"seat {seat.mass:g} kg at x = {seat.position:g} m, "
                     f"{seat.natural_frequency:.3g} Hz on a rigid floor")
    lines = ["Half-car modes (eigenvalues of A; each named by its dominant coordinate)",
             f"pitch inertia {float(hc.pitch_inertia):.6g} kg m^2 (dynamic index "
             f"{float(hc.dynamic_index):.4f}{'' if car.pitch_inertia is not None else ', default'}"
             f"), {seat_text}",
             f"{'mode':<11}{'f_n Hz':>9}{'f_d Hz':>9}{'zeta':>8}{'share':>8}"]
    for name, m in modes.items():
        lines.append(f"{name:<11}{m['natural_hz']:>9.4f}{m['damped_hz']:>9.4f}"
                     f"{m['damping_ratio']:>8.3f}{m['share']:>8.3f}")
    return data, "\n".join(lines)


def full_car_modes_report(fc, pitch_given: bool):
    """(data, text) of the full car's named modes (so.modes; each named by its shape)."""
    from ...spectra.response import modes as model_modes

    modes = model_modes(fc)
    inputs = {k: float(getattr(fc, k)) for k in ("roll_inertia", "front_track", "rear_track",
                                                  "pitch_inertia", "front_anti_roll_stiffness",
                                                  "rear_anti_roll_stiffness")}
    data = {"model": "full-car", "inputs": inputs, "pitch_inertia_given": pitch_given,
            "seat": fc.seat_kind, "modes": modes}
    lines = ["Full-car modes (eigenvalues of A; each named by its shape's energy share)",
             f"roll inertia {inputs['roll_inertia']:.6g} kg m^2, tracks "
             f"{inputs['front_track']:g} / {inputs['rear_track']:g} m, pitch inertia "
             f"{inputs['pitch_inertia']:.6g} kg m^2"
             f"{'' if pitch_given else ' (dynamic index 1: the vehicle gives none)'}"
             ", anti-roll bars "
             f"{inputs['front_anti_roll_stiffness']:g} / "
             f"{inputs['rear_anti_roll_stiffness']:g} N m/rad, seat {fc.seat_kind}",
             f"{'mode':<12}{'f_n Hz':>9}{'f_d Hz':>9}{'zeta':>8}{'share':>8}"]
    for name, m in modes.items():
        lines.append(f"{name:<12}{m['natural_hz']:>9.4f}{m['damped_hz']:>9.4f}"
                     f"{m['damping_ratio']:>8.3f}{m['share']:>8.3f}")
    return data, "\n".join(lines)


def quarter_car_modes_report(car):
    """(data, text) of the front and rear corners' natural frequencies and modes."""
    from ...models.quarter_car import modes, natural_frequencies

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
