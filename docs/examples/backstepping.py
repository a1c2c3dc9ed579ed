"""Two-step tuning-function backstepping of a strict-feedback plant with a dead zone at its input.

In the spirit of Zhou, Wen and Yang (2006): the dead zone is D(v) = m v + d(v) with |d| <= rho and
m >= m_min, the unknown 1/m is estimated (varrhohat) and d is dominated by a robust term.

    plant   x1' = x2 + theta x1^2,   x2' = theta x1 x2 + D(v),   y = x1 tracks y_d = sin(t)/2
    law     z1 = x1 - y_d,  alpha1 = -c1 z1 - theta_hat x1^2,  tau1 = x1^2 z1
            z2 = x2 - y_d' - alpha1,  tau2 = tau1 + w2 z2,  w2 = x1 x2 - (d alpha1/d x1) x1^2
            v  = varrhohat (alpha2 + y_d'') - k* sgn(z2),  thetahat' = gamma tau2,
            varrhohat' = -eta z2 (alpha2 + y_d'')
    steps   B1: V1 = z1^2/2 + (theta - thetahat)^2/(2 gamma),
                V1' = -c1 z1^2 + z1 z2 + (theta - thetahat)(tau1 - thetahat'/gamma)
            B2: V2 = V1 + z2^2/2 + m (varrhohat - 1/m)^2/(2 eta),  V2' <= -c1 z1^2 - c2 z2^2 when k* >= rho/m_min

The law is written once (dzsym.tuning_function_design); every step's derivation, with its own
candidate, and the closed loop come from it (dzsym.backstepping_derivations,
dzsym.backstepping_closed_loop), and dzsym checks on load that every step's rates are the loop's.
"""

from dataclasses import replace

import sympy as sp

from dzsym import (
    Case,
    DeadZone,
    DeadZoneBounds,
    Dissipation,
    Horizons,
    StrictFeedbackPlant,
    backstepping_closed_loop,
    backstepping_derivations,
    tuning_function_design,
)

t, x1, x2 = sp.symbols("t x1 x2", real=True)
theta = sp.Symbol("theta", real=True)
PLANT = StrictFeedbackPlant("strict_feedback", states=(x1, x2), unknowns=(theta,),
                            regressors=((x1**2,), (x1 * x2,)), time=t)
c1, c2, gamma, eta, k_star = sp.symbols("c_1 c_2 gamma eta k_star", positive=True)
DESIGN = tuning_function_design(PLANT, name="backstepping", title="Two-step tuning-function backstepping with "
                                "a dead zone", source="docs/examples/backstepping.py", gains=(c1, c2),
                                gamma=gamma, eta=eta, k_star=k_star)
LAW = DESIGN.law
DESIGN_VALUES = {c1: 2.0, c2: 2.0, gamma: 1.0, eta: 1.0, k_star: 1.0}
BOUNDS = DeadZoneBounds(b_r=(0.1, 0.4), b_l=(-0.4, -0.1), m=(0.8, 1.2))


def derivations(law=LAW):
    return backstepping_derivations(DESIGN, law, final_statement="V2' <= -c_1 z_1^2 - c_2 z_2^2")


def closed_loop(law=LAW):
    return backstepping_closed_loop(DESIGN, law, reference=sp.sin(t) / 2, true_values={theta: 0.5},
                                    dead_zone=DeadZone(b_r=0.3, b_l=-0.25, m_r=1.0), design_values=DESIGN_VALUES,
                                    initial_state=(0.3, 0.0),
                                    initial_estimates={DESIGN.thetahat[0]: 0.0, DESIGN.varrhohat: 1.0})


def rebuild(law):
    """The case built from another law: ``dzsym mutate`` edits the law once and every step sees it."""
    return replace(CASE, derivations=derivations(law), loop=closed_loop(law), law=law)


CASE = Case(
    name="backstepping", title=LAW.title, source=LAW.source,
    derivations=derivations(),
    loop=closed_loop(),
    bounds=BOUNDS,
    state_box={"x1": (-0.5, 0.5), "x2": (-0.5, 0.5)},
    properties=("bounded", "lyapunov", "dissipation", "energy", "rate"),
    dissipation=Dissipation(rates=(("c_1", "z_1"), ("c_2", "z_2")), claim="B2: V2' <= -c_1 z_1^2 - c_2 z_2^2"),
    horizons=Horizons(dt=1e-3, t_final=5.0, check=1.0),
    hypothesis_values=BOUNDS.named_values(),
    # Far from the boxes the regressors x1^2 and x1 x2 make the loop stiff for a 1 ms step.
    state_spreads=(1.0, 2.0),
    law=LAW,
    rebuild=rebuild,
)
