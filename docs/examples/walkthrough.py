# %% [markdown]
# # dzsym in a notebook
#
# A notebook-style walkthrough (cells marked `# %%`, as Jupyter, VS Code and jupytext read them); a
# test executes this file, so it cannot rot. Every object below shows itself in Jupyter: a case and a
# verdict as HTML, a derivation as LaTeX, a run as a picture.

# %%
from pathlib import Path

import control
import numpy as np

import dzsym

here = Path(__file__).parent if "__file__" in globals() else Path("docs/examples")
case = dzsym.load_case(str(here / "first_order.py"))
case  # in Jupyter: the declaration, its claims, its loop

# %% The derivation the provers decide (LaTeX in Jupyter)
derivation = case.derivations[0]
derivation

# %% Prove or refute each claim
verdicts = dzsym.verify(case)
[(v.claim_id, v.verdict, v.status) for v in verdicts]

# %% The refuted claim's counterexample, re-evaluated exactly (HTML in Jupyter)
refuted = next(v for v in verdicts if v.verdict == "refuted")
refuted

# %% Simulate the closed loop on another dead zone (a picture in Jupyter)
run = dzsym.simulate(case.loop, t_final=2.0, dt=1e-4, parameters={"b_r": 0.45, "b_l": -0.2})
run

# %% The claimed properties along that run
results = dzsym.check_case(case, run)
{name: result.holds for name, result in results.items()}

# %% The same loop in python-control
system = dzsym.to_iosystem(case.loop)
times = np.linspace(0.0, 0.5, 51)
response = control.input_output_response(system, times, initial_state=case.loop.initial_state)
linear = control.linearize(system, np.array(case.loop.initial_state, dtype=float), 0, t=0.0)
response.states.shape, linear.A.shape
