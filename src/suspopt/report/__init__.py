"""The whole reference study as a folder of figures, tables, a summary and a page to read.

:func:`run_study` computes (with the numerical modules; one batched call per
figure), :mod:`suspopt.plots.figures` draws, :func:`write_report` writes.  The study is
the reference report's three tasks, done on any car and route:

* Task 1: natural frequencies and modes of the front and rear corners
  (Eqs. 23-24 and the eigenvalues of A, Eq. 12), and the three transfer
  functions road -> acceleration, travel, tyre force (Figs. 3-5);
* Task 2 (front corner, road Phi = 10e-6, w = 2.5 at 80 km/h): response PSDs
  (Fig. 6, Eq. 25), rms against damping 1000:100:9000 Ns/m for stiffnesses
  [0.5, 0.75, 1, 1.25, 1.5, 2] x the car's front stiffness (Figs. 7-8, Eq. 26, on
  the report's Riemann rule), the optimal damping per stiffness (Table 2 and
  Fig. 9, with the continuous optimiser's curve) and the comfort/grip Pareto front;
* Task 3 (front corner, the route): Wk-weighted rms against speed per road type,
  the plan with every segment at its speed limit (Eq. 27), the report's two
  hand-made plans (Tables 4 and 5, on the reference route), the optimised speed
  plan under the EU exposure limit value A(8) = 1.15 m/s^2, and the suspension +
  speed co-design;
* the half car (:mod:`.model_section`, issue 10): heave, pitch and seat transfer functions
  at the Task 2 speed with the wheelbase-filter notches, the speed plan at the seat
  against the plan at the body with the binding axis, and the flat-ride front/rear
  ride-frequency study against Olley's rule.

The package, one concept a module: :mod:`.definition` (the study's roads, speeds, grids
and labels), :mod:`.study` (its result :class:`Study`), :mod:`.compute`
(:func:`run_study`, one function per step; Tasks 1-2 in a second thread beside Task 3
and the model section), :mod:`.tables` (CSV tables with their units and
``summary.json``), :mod:`.figures`, :mod:`.prose` (the sections' text), :mod:`.findings`
(the Inputs section, each section's one-sentence finding and its key numbers),
:mod:`.render` (Markdown and HTML: contents, sections, tables with units in their
headers) and :mod:`.writer` (:func:`write_report`, :func:`make_report`).  The section on
the two-axle model is computed by :mod:`.model_section` (on the public API; its physics
is :mod:`suspopt.optimise.analyses`), written by :mod:`.model_prose` and drawn by
:mod:`suspopt.plots.model_figures`.

Example
-------
>>> import suspopt as so
>>> study = so.report.run_study()              # doctest: +SKIP
>>> figs = study.figures()                     # the report's figures, as matplotlib Figures
>>> so.report.write_report(study, "my-report")  # or: suspopt report --out my-report
"""

from __future__ import annotations

from .compute import STEPS, run_study
from .study import (
    HAND_PLANS,
    TASK2_DAMPING,
    TASK2_ROAD,
    TASK2_SPEED_KMH,
    TASK2_STIFFNESS_FACTORS,
    Study,
)
from .writer import REPORT_MARKER, check_report_folder, make_report, write_report

__all__ = ["Study", "run_study", "write_report", "make_report", "check_report_folder",
           "REPORT_MARKER", "STEPS", "TASK2_ROAD", "TASK2_SPEED_KMH", "TASK2_STIFFNESS_FACTORS",
           "TASK2_DAMPING", "HAND_PLANS"]
