"""What an experiment returns, and the small helpers the two papers' experiments share."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from dzsym.errors import ModelError
from dzsym.testing.properties import CHECK_ATOL, CHECK_RTOL

__all__ = ["METHODS", "ExperimentResult", "figure", "integrator"]

#: How an experiment's runs are made: the compiled adaptive integrator with events, or fixed-step RK4.
METHODS = ("adaptive", "rk4")


@dataclass(frozen=True)
class ExperimentResult:
    """Figures and numbers of one paper's experiments.

    Parameters
    ----------
    name : str
    figures : dict of str to matplotlib.figure.Figure
        ``{"fig04": Figure, ...}`` named after the paper's figures.
    measured : dict of str to float
        What we measured (envelopes ``max |x_tilde_1|`` over a window, ranges of ``s/eps`` ...).
    reported : dict of str to str
        What the paper reports for the same quantity (read from its text or axis labels).
    settings : dict
        Horizon, step and the choices made.
    """

    name: str
    figures: dict
    measured: dict
    reported: dict
    settings: dict = field(default_factory=dict)

    def table(self) -> str:
        """Measured beside reported, one line per quantity."""
        width = max(len(k) for k in self.measured) if self.measured else 10
        lines = [f"{'quantity':<{width}}  {'measured':>12}  reported"]
        for key, value in self.measured.items():
            lines.append(f"{key:<{width}}  {value:>12.4g}  {self.reported.get(key, '-')}")
        return "\n".join(lines)

    def save(self, directory) -> list:
        """Write every figure as ``DIR/<name>.png``; returns the paths."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        paths = []
        for key, fig in self.figures.items():
            path = directory / f"{key}.png"
            fig.savefig(path, dpi=110, bbox_inches="tight")
            paths.append(path)
        return paths


def figure(rows=1, cols=1, *, figsize=None, **kwargs):
    """A matplotlib figure made without pyplot: no display needed, and the user's backend is left alone."""
    from matplotlib.figure import Figure  # deferred: matplotlib is 0.4 s of every dzsym command's start-up

    fig = Figure(figsize=figsize)
    return fig, fig.subplots(rows, cols, **kwargs)



def integrator(method: str) -> dict:
    """The :func:`~dzsym.simulate.integrate.simulate` options of ``method``: ``"adaptive"`` at the property
    checks' tolerances (their samples every ``dt * decimation``, from the dense output), or ``"rk4"``."""
    if method not in METHODS:
        raise ModelError(f"method={method!r} must be one of {METHODS}")
    if method == "rk4":
        return {"method": "rk4"}
    return {"method": "adaptive", "rtol": CHECK_RTOL, "atol": CHECK_ATOL}
