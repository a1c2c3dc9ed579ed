"""Paper 000 (Jasim), section 4: Figs. 2-5, theorems 1 and 2 on the LuGre link.

Fig. 2 / Fig. 4: tracking, errors, estimates, observer states and control action of theorem 1 /
theorem 2; Fig. 3 / Fig. 5: the control action with and without the dead zone. "Without the dead
zone" is the dead zone of zero width (``b_r = 1e-9``, ``b_l = -1e-9``, ``m = 1``): the closed loop
keeps its structure. The paper's horizon is 12 s. ``sets`` picks the projection sets: the paper's
exclude the true ``|Psi|`` under our reading of the lost LuGre values (see THEORY.md), so the
default is ``"consistent"``; both are measured.
"""

from __future__ import annotations

import numpy as np

from dzsym.experiments.common import ExperimentResult, figure, integrator
from dzsym.simulate.integrate import simulate

__all__ = ["run", "REPORTED"]

NO_DEAD_ZONE = {"b_r": 1e-9, "b_l": -1e-9, "m_r": 1.0, "m_l": 1.0}

REPORTED = {
    "T1 max|x_tilde_1| t>=6": "position error approaches a small bound (Fig. 2B; axis -0.6..0.2)",
    "T2 max|x_tilde_1| t>=6": "excellent tracking (Fig. 4B)",
    "T1 max|s| t>=0.5": "barely reaches eps = 0.01 after t = 0.5 s (Fig. 2F)",
    "T1 Psihat_1 final": "~0.02 (Fig. 2I axis), inside its set",
    "T1 Psihat_2 final": "~0.02 (Fig. 2J axis), inside its set",
    "T1 Psihat_3 final": "~6e-3 (Fig. 2K axis), inside its set",
    "T1 max|v|": "~15 (Fig. 2L/3 axis -15..10)",
    "T2 max|v|": "similar, with spikes from sgn(s_eps) (Fig. 5)",
    "T1 v with/without dead zone, max diff": "similar except sharp edges (Fig. 3)",
    "T2 v with/without dead zone, max diff": "more similar than theorem 1 (Fig. 5)",
    "T1 paper sets max|x_tilde_1| t>=6": "-",
}


def run(theorem_1, theorem_2, *, t_final: float = 12.0, dt: float = 1e-4, decimation: int = 10,
        sets: str = "consistent", compiled: bool = True, method: str = "adaptive") -> ExperimentResult:
    """Simulate Figs. 2-5 of paper 000 and measure tracking, estimates and control action.

    Parameters
    ----------
    theorem_1, theorem_2 : dzsym.derive.case.Case
        Theorems 1 and 2 on the LuGre link, with the presets ``"paper"`` and ``"consistent"``.
    t_final : float
        Horizon (the paper's is 12 s).
    dt, decimation : float, int
        The samples every ``dt * decimation`` (RK4: its step ``dt``).
    sets : {"consistent", "paper"}
        Projection sets (the cases' preset) of the figures' runs.
    compiled : bool
    method : {"adaptive", "rk4"}
        The compiled adaptive integrator with events (at the property checks' tolerances) or RK4 at ``dt``.

    Returns
    -------
    ExperimentResult
    """
    after = min(6.0, t_final / 2)
    cases = {"T1": theorem_1, "T2": theorem_2}

    def sim(key, preset, **overrides):
        chosen = cases[key].preset_values(preset)
        return simulate(cases[key].loop, t_final=t_final, dt=dt, decimation=decimation, compiled=compiled,
                        parameters={**chosen.parameters, **overrides} or None,
                        initial_state=chosen.initial_state or None, **integrator(method))

    runs = {k: sim(k, sets) for k in cases}
    bare = {k: sim(k, sets, **NO_DEAD_ZONE) for k in cases}
    measured, figures = {}, {}
    for key in ("T1", "T2"):
        r = runs[key]
        measured[f"{key} max|x_tilde_1| t>=6"] = r.envelope("x_tilde_1", after)
        measured[f"{key} max|v|"] = float(np.max(np.abs(r["v"])))
        measured[f"{key} v with/without dead zone, max diff"] = float(np.max(np.abs(r["v"] - bare[key]["v"])))
    measured["T1 max|s| t>=0.5"] = runs["T1"].envelope("s", min(0.5, t_final / 2))
    for i in (1, 2, 3):
        measured[f"T1 Psihat_{i} final"] = float(runs["T1"][f"Psihat_{i}"][-1])
    paper_sets = sim("T1", "paper")
    measured["T1 paper sets max|x_tilde_1| t>=6"] = paper_sets.envelope("x_tilde_1", after)

    for key, fig_key, names in (("T1", "fig02", ["Phihat", "Psihat_1", "Psihat_2", "Psihat_3"]),
                                ("T2", "fig04", ["Phihat", "betahat", "Psihat_1", "Psihat_2", "Psihat_3"])):
        r = runs[key]
        panels = [("x_1 and x_d", [("q", r["q"]), ("x_d", r["x_d"])]),
                  ("position error", [("x_tilde_1", r["x_tilde_1"])]),
                  ("velocity error", [("x_tilde_2", r["x_tilde_2"])]),
                  ("filtered error s", [("s", r["s"])]),
                  ("s_eps", [("s_eps", r["s_eps"])]),
                  ("unmeasured z and Z_hat", [("z", r["z_1"]), ("Zhat_1", r["Zhat_1"]), ("Zhat_2", r["Zhat_2"])])]
        panels += [(n, [(n, r[n])]) for n in names]
        panels.append(("control action v", [("v", r["v"])]))
        rows = int(np.ceil(len(panels) / 3))
        fig, axes = figure(rows, 3, figsize=(12, 2.4 * rows), squeeze=False)
        for ax, (title, curves) in zip(axes.flat, panels):
            for label, y in curves:
                ax.plot(r.t, y, lw=0.7, label=label)
            ax.set_title(title, fontsize=9)
            ax.set_xlabel("Time (sec)", fontsize=8)
            if len(curves) > 1:
                ax.legend(fontsize=7)
        for ax in list(axes.flat)[len(panels):]:
            ax.set_visible(False)
        fig.suptitle(f"Theorem {key[1]} on the LuGre link (sets={sets!r})")
        fig.tight_layout()
        figures[fig_key] = fig
    for key, fig_key in (("T1", "fig03"), ("T2", "fig05")):
        fig, axes = figure(2, 1, figsize=(6.4, 5), sharex=True)
        axes[0].plot(runs[key].t, runs[key]["v"], lw=0.7)
        axes[0].set_title("v(t): with dead zone", fontsize=9)
        axes[1].plot(bare[key].t, bare[key]["v"], lw=0.7)
        axes[1].set_title("v(t): without dead zone", fontsize=9)
        axes[1].set_xlabel("Time (sec)")
        figures[fig_key] = fig
    return ExperimentResult(name="paper000", figures=figures, measured=measured, reported=REPORTED,
                            settings={"t_final": t_final, "dt": dt, "sets": sets, "window_start": after,
                                      **integrator(method)})

