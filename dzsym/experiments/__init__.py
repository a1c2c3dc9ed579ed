"""The papers' simulation experiments, as data: each returns its figures and measured numbers.

``python -m dzsym.experiments.paper001 --out DIR`` (Figs. 4-11 of paper 001) and
``python -m dzsym.experiments.paper000 --out DIR`` (Figs. 2-5 of paper 000) save PNGs and print
the measured envelopes beside the reported ones. A short ``t_final`` gives a quick check.
"""

from __future__ import annotations

from dzsym.experiments.common import ExperimentResult

__all__ = ["ExperimentResult"]
