"""``pcosim paper``: the seed paper's FE figures from our FE catenary, beside ASM2.

The paper is made of *parts*; each writes its PNG figures into the output folder and
returns a JSON-ready dict of numbers, and :func:`write_paper` gathers them in
``paper.json``. The parts are registered in :data:`PARTS` (name -> function; both in
:mod:`.parts`):

- ``static`` (:mod:`.static`): Figs. 7, 8, 10-13 and Table 1 -- k_z along a span, the static
  deflection, the wavelength of the v = 0 harmonic response and the fitted mu, the ASM1
  critical speed, the contact-wire height under gravity and its spectrum;
- ``dynamic`` (:mod:`.dynamic`): Figs. 14-16 and 18 -- sigma against speed from FE
  co-simulations, their harmonics and histories, and the trailing pantograph's sigma against
  the separation from the monolithic FE solver.

Every part's dict holds ``figures`` (file names), ``checks`` (rows of quantity, ours,
paper, target, pass; :mod:`.tables` formats them for the command line) and its numbers
per figure. SI units throughout (m, N, kg, s; frequencies in Hz where the key says so).
"""
from __future__ import annotations

from ...stats import harmonics_of_record
from .dynamic import paper_dynamic
from .parts import PARTS, write_paper
from .pieces import (asm2_fit, fe_point_deflection, fit_ranges, height_spectrum, largest_harmonics,
                     string_deflection, wavelength_sweep)
from .reference import DYNAMIC, JOBS_RANGE, PAPER, check_row
from .runs import cosim_result, cosim_study, monolithic_case, run_cosims, run_monolithic
from .static import paper_static
from .tables import cmd_paper

__all__ = ["PAPER", "PARTS", "DYNAMIC", "JOBS_RANGE", "paper_static", "paper_dynamic", "write_paper", "cmd_paper",
           "harmonics_of_record", "asm2_fit", "cosim_study", "cosim_result", "run_cosims", "monolithic_case",
           "run_monolithic",
           "string_deflection", "fe_point_deflection", "wavelength_sweep", "fit_ranges", "height_spectrum",
           "largest_harmonics", "check_row"]
