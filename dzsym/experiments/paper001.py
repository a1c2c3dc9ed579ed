"""Paper 001 (Sato and Tsuruta 2005), section V: Figs. 4-11, law W against law S.

Each figure's run uses the example's values (k_d = 10, gamma = eta = 0.5, lambda = 10, eps = 0.1,
k* = 2.5, delta = 0.01, x(0) = [-2.5, 3.5], x_d = 2.5 sin t) with the changes the paper names.
The envelopes are ``max |x_tilde_1|`` over ``t in [10, t_final]`` (the paper plots [10, 50] s).
The step is ``dt = 1e-4``: the first 0.1 s from this x(0) drives x_2 to ~40 and is stiff.
"""

from __future__ import annotations

import numpy as np

from dzsym.experiments.common import ExperimentResult, figure, integrator
from dzsym.simulate.integrate import simulate

__all__ = ["run", "REPORTED"]

#: What the paper shows, read from its text and the axis labels of each figure.
REPORTED = {
    "fig04 W case 1": "within ~±0.015 (axis ±0.015)",
    "fig04 S case 1": "smaller than W",
    "fig05 W case 2": "within ~±0.015 (axis -0.015..0.02)",
    "fig05 S case 2": "smaller than W",
    "fig06 W eps=0.1": "within ~±0.015",
    "fig06 W eps=0.01": "smaller than eps=0.1",
    "fig07 s/eps max|.| eps=0.1": "axis -2..1.5",
    "fig08 s/eps max|.| eps=0.01": "axis ±8; fluctuates between ±1 (chatter)",
    "fig08 fraction |s/eps|>=1 (sat switching) eps=0.01": "high-frequency fluctuation",
    "fig07 fraction |s/eps|>=1 eps=0.1": "-",
    "fig09 S delta=0.1": "larger than delta=0.01",
    "fig09 S delta=0.01": "~±6e-3 (axis -8e-3..6e-3)",
    "fig10 S b_l=-0.7 b_r=0.6": "~±4e-3 (axis -5e-3..4e-3)",
    "fig10 S b_l=-0.6 b_r=0.5": "~±4e-3",
    "fig11 S b_l=-0.7 b_r=0.6 m=1.25": "~±4e-3 (axis -5e-3..4e-3)",
    "fig11 S b_l=-0.6 b_r=0.5 m=1": "~±4e-3",
}

WIDEST = {"b_l": -0.7, "b_r": 0.6}
STEEPEST = {"b_l": -0.7, "b_r": 0.6, "m_r": 1.25, "m_l": 1.25}


def run(law_w, law_s, *, t_final: float = 50.0, dt: float = 1e-4, decimation: int = 10,
        window_start: float = 10.0, compiled: bool = True, method: str = "adaptive") -> ExperimentResult:
    """Simulate Figs. 4-11 of paper 001 and measure the envelopes.

    Parameters
    ----------
    law_w, law_s : dzsym.derive.case.Case
        Laws W and S on paper 001's plant, with the presets ``"case 1"`` and ``"case 2"`` (the
        paper's two initial estimates).
    t_final : float
        Horizon (the paper's is 50 s). With ``t_final <= window_start`` the window becomes the
        last half of the run.
    dt, decimation : float, int
        The samples every ``dt * decimation`` (RK4: its step ``dt``).
    window_start : float
        Start of the envelope window.
    compiled : bool
        Use compiled C.
    method : {"adaptive", "rk4"}
        The compiled adaptive integrator with events (at the property checks' tolerances) or RK4 at ``dt``.

    Returns
    -------
    ExperimentResult
    """
    start = window_start if t_final > window_start else t_final / 2
    laws = {"W": law_w, "S": law_s}
    cache = {}

    def sim(law, case="case 1", dec=decimation, **overrides):
        key = (law, case, dec, tuple(sorted(overrides.items())))
        if key not in cache:
            chosen = laws[law].preset_values(case)
            cache[key] = simulate(laws[law].loop, t_final=t_final, dt=dt, decimation=dec,
                                  parameters={**chosen.parameters, **overrides} or None,
                                  initial_state=chosen.initial_state or None, compiled=compiled,
                                  **integrator(method))
        return cache[key]

    measured, figures = {}, {}

    def error_figure(key, title, runs):
        fig, ax = figure(figsize=(6.4, 3.2))
        for label, r in runs:
            part = r.window(start)
            ax.plot(part.t, part["x_tilde_1"], label=label, lw=0.8)
        ax.set(xlabel="Time t [s]", ylabel="Errors", title=title)
        ax.legend(loc="upper right")
        figures[key] = fig

    for fig_key, case in (("fig04", "case 1"), ("fig05", "case 2")):
        w, s = sim("W", case), sim("S", case)
        measured[f"{fig_key} W {case}"] = w.envelope("x_tilde_1", start)
        measured[f"{fig_key} S {case}"] = s.envelope("x_tilde_1", start)
        error_figure(fig_key, f"Error signals of {case.capitalize()}", [("Wang's method", w), ("proposed method", s)])

    eps_runs = {eps: sim("W", dec=1, epsilon=eps) for eps in (0.1, 0.01)}
    for eps, r in eps_runs.items():
        measured[f"fig06 W eps={eps:g}"] = r.envelope("x_tilde_1", start)
    error_figure("fig06", "Error signals for eps = 0.1 and 0.01 (law W)",
                 [(f"eps={eps:g}", r) for eps, r in eps_runs.items()])
    for fig_key, eps in (("fig07", 0.1), ("fig08", 0.01)):
        part = eps_runs[eps].window(start)
        ratio = part["s"] / eps
        measured[f"{fig_key} s/eps max|.| eps={eps:g}"] = float(np.max(np.abs(ratio)))
        label = f"{fig_key} fraction |s/eps|>=1 (sat switching) eps={eps:g}" if eps == 0.01 else \
            f"{fig_key} fraction |s/eps|>=1 eps={eps:g}"
        measured[label] = float(np.mean(np.abs(ratio) >= 1.0))
        fig, ax = figure(figsize=(6.4, 3.2))
        shown = part if eps == 0.1 else part.window(start, min(start + 10.0, part.t[-1]))
        ax.plot(shown.t, shown["s"] / eps, lw=0.6)
        ax.axhline(1, color="k", lw=0.5, ls=":")
        ax.axhline(-1, color="k", lw=0.5, ls=":")
        ax.set(xlabel="Time t [s]", ylabel="s/eps", title=f"s(t)/eps with eps = {eps:g} (law W)")
        figures[fig_key] = fig

    delta_runs = {d: sim("S", delta=d) for d in (0.1, 0.01)}
    for d, r in delta_runs.items():
        measured[f"fig09 S delta={d:g}"] = r.envelope("x_tilde_1", start)
    error_figure("fig09", "Error signals for delta = 0.1 and 0.01 (law S)",
                 [(f"delta={d:g}", r) for d, r in delta_runs.items()])

    nominal = sim("S")
    widest, steepest = sim("S", **WIDEST), sim("S", **STEEPEST)
    measured["fig10 S b_l=-0.7 b_r=0.6"] = widest.envelope("x_tilde_1", start)
    measured["fig10 S b_l=-0.6 b_r=0.5"] = nominal.envelope("x_tilde_1", start)
    measured["fig11 S b_l=-0.7 b_r=0.6 m=1.25"] = steepest.envelope("x_tilde_1", start)
    measured["fig11 S b_l=-0.6 b_r=0.5 m=1"] = nominal.envelope("x_tilde_1", start)
    error_figure("fig10", "Error signals for b_l = -0.7, b_r = 0.6 (law S)",
                 [("b_l=-0.7, b_r=0.6", widest), ("b_l=-0.6, b_r=0.5", nominal)])
    error_figure("fig11", "Error signals for b_l = -0.7, b_r = 0.6, m = 1.25 (law S)",
                 [("b_l=-0.7, b_r=0.6, m=1.25", steepest), ("b_l=-0.6, b_r=0.5, m=1", nominal)])
    # Also law W on the widest and steepest dead zones (the paper shows only law S there).
    measured["extra W b_l=-0.7 b_r=0.6 m=1.25"] = sim("W", **STEEPEST).envelope("x_tilde_1", start)
    return ExperimentResult(
        name="paper001", figures=figures, measured=measured, reported=REPORTED,
        settings={"t_final": t_final, "dt": dt, "decimation": decimation, "window": (start, t_final),
                  **integrator(method),
                  "note": "eps runs use decimation 1 so that s/eps chatter is resolved"},
    )

