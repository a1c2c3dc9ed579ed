"""A two-link planar arm with a dead zone on each joint, under a robust adaptive Slotine-Li law.

    plant   M(q) q'' + C(q, q') q' + g(q) = u,   u_j = D_j(v_j) = m_j v_j + d_j(v_j),   |d_j| <= rho_j
            (two uniform links of masses m1, m2 and lengths l1, l2, gravity g0, an unknown payload
            m_p at the tip; linear in theta = (theta_1, ..., theta_5))
    error   q~ = q - q_d,   s = q~' + lambda q~,   q_r' = q_d' - lambda q~,   q_r'' = q_d'' - lambda q~'
    law     w_j = (Y thetahat)_j - k_dj s_j - k*_j tanh(s_j/eps),   v_j = phihat_j w_j
            thetahat' = -Gamma Y^T s,   phihat_j' = -eta_j w_j s_j
    V       s^T M(q) s/2 + sum (thetahat_i - theta_i)^2/(2 gamma_i) + sum m_j (phihat_j - 1/m_j)^2/(2 eta_j)
    claims  A1: V' <= -s^T K_D s + 0.2785 eps (k*_1 + k*_2) when k*_j >= rho_j (Polycarpou and Ioannou's lemma);
            A1-no-gain-2: without joint 2's robust gain, refuted;
            A1-no-skew (finding): the same law with a C whose C q' is the plant's but M' - 2C is not
            skew-symmetric (the law's Coriolis term C q_r' then differs), refuted.

``M s' = m o v + d - C s - Y theta`` is Slotine and Li's error equation; ``V'`` is ``s^T (M s') +
s^T M' s / 2 + ...``, whose ``s^T (M'/2 - C) s`` vanishes because ``M' - 2C`` is skew-symmetric for
this ``M`` and ``C`` (checked symbolically, ``dzsym list``). The phihat_j make up for each channel's
unknown slope (``m_j phihat_j w_j = w_j + m_j (phihat_j - 1/m_j) w_j``), the tanh terms for each
``d_j``. The law is written once: :func:`dzsym.manipulator_case` builds the derivation the provers
decide and the loop that is generated, simulated and swept, each channel's dead zone drawn in its
own bounds.
"""

import sympy as sp

from dzsym import (
    Assumption,
    Claim,
    DeadZone,
    DeadZoneBounds,
    Dissipation,
    Estimate,
    EulerLagrangePlant,
    Horizons,
    christoffel_coriolis,
    manipulator_case,
    manipulator_derivation,
    manipulator_law,
    manipulator_signals,
)
from dzsym.model.smooth import POLYCARPOU_IOANNOU

# -- the plant: two uniform links, a payload at the tip ----------------------------------------------
t = sp.Symbol("t", real=True)
q1, q2, qdot1, qdot2 = sp.symbols("q1 q2 qdot1 qdot2", real=True)
theta = sp.symbols("theta_1:6", real=True)
m1, m2, l1, l2, g0, m_p = sp.symbols("m1 m2 l1 l2 g0 m_p", positive=True)
c2 = sp.cos(q2)
MASS = sp.Matrix([[theta[0] + theta[1] + 2 * theta[2] * c2, theta[1] + theta[2] * c2],
                  [theta[1] + theta[2] * c2, theta[1]]])
GRAVITY = sp.Matrix([theta[3] * sp.cos(q1) + theta[4] * sp.cos(q1 + q2), theta[4] * sp.cos(q1 + q2)])
PHYSICAL = {theta[0]: m1 * l1**2 / 3 + (m2 + m_p) * l1**2,      # link 1 about its joint, link 2 and payload at l1
            theta[1]: m2 * l2**2 / 3 + m_p * l2**2,              # link 2 and payload about joint 2
            theta[2]: l1 * l2 * (m2 / 2 + m_p),
            theta[3]: g0 * l1 * (m1 / 2 + m2 + m_p),
            theta[4]: g0 * l2 * (m2 / 2 + m_p)}
PLANT = EulerLagrangePlant(
    "two_link_arm", time=t, q=(q1, q2), qdot=(qdot1, qdot2), mass=MASS,
    coriolis=christoffel_coriolis(MASS, (q1, q2), (qdot1, qdot2)), gravity=GRAVITY, theta=theta,
    parameters=PHYSICAL, true_values={m1: 1.0, m2: 0.8, l1: 0.5, l2: 0.4, g0: 9.81, m_p: 0.3},
)

# -- the law, written once, in the builder's signal symbols ------------------------------------------
signals = manipulator_signals(PLANT)
s, Y = signals.s, signals.Y
thetahat = sp.symbols("thetahat_1:6", real=True)
phihat = sp.symbols("phihat_1:3", real=True)
k_d = sp.symbols("k_d1:3", positive=True)
k_star = sp.symbols("k_star1:3", positive=True)
gamma = sp.symbols("gamma_1:6", positive=True)
eta = sp.symbols("eta_1:3", positive=True)
eps, lam = sp.symbols("epsilon lambda", positive=True)
rho = sp.symbols("rho_1:3", positive=True)

W = [sum(Y[j, i] * thetahat[i] for i in range(5)) - k_d[j] * s[j] - k_star[j] * sp.tanh(s[j] / eps) for j in range(2)]
COMMAND = tuple(sp.expand(phihat[j] * W[j]) for j in range(2))  # a sum of terms, each one mutation's target
ESTIMATES = {**{thetahat[i]: Estimate(-gamma[i] * sum(Y[j, i] * s[j] for j in range(2)), gain=gamma[i], start=0.0,
                                      of=theta[i]) for i in range(5)},
             **{phihat[j]: Estimate(-eta[j] * W[j] * s[j], gain=eta[j], start=1.0, of=1 / signals.m[j])
                for j in range(2)}}
DESIGN_VALUES = {k_d[0]: 8.0, k_d[1]: 4.0, k_star[0]: 0.8, k_star[1]: 0.5, **dict.fromkeys(gamma, 2.0),
                 eta[0]: 1.0, eta[1]: 1.0, eps: 0.05, lam: 2.0}
BOUNDS = (DeadZoneBounds(b_r=(0.1, 0.5), b_l=(-0.5, -0.1), m=(0.8, 1.2)),      # joint 1: rho_1 = 0.6
          DeadZoneBounds(b_r=(0.05, 0.3), b_l=(-0.3, -0.05), m=(0.7, 1.1)))    # joint 2: rho_2 = 0.33

REFERENCE = (sp.sin(t), sp.cos(t) / 2)                                          # q_d(t) per joint
DEAD_ZONES = (DeadZone(b_r=0.4, b_l=-0.3, m_r=1.1), DeadZone(b_r=0.2, b_l=-0.25, m_r=0.9))  # the true ones
INITIAL_STATE = (0.5, 0.2, 0.0, 0.0)                                            # q(0), q'(0)

KAPPA = POLYCARPOU_IOANNOU
BOUND = -k_d[0] * s[0]**2 - k_d[1] * s[1]**2 + KAPPA * eps * (k_star[0] + k_star[1])
HYPOTHESES = (*(Assumption(f"disturbance bound {j + 1}", sp.Abs(signals.d[j]) <= rho[j], f"|d_{j + 1}| <= rho_{j + 1}")
                for j in range(2)),
              *(Assumption(f"robust gain {j + 1}", k_star[j] >= rho[j], f"k*_{j + 1} >= rho_{j + 1}") for j in range(2)),
              # M(q) > 0 for every q2 (M_22 > 0, det M >= theta_1 theta_2 - theta_3^2 > 0): true of any arm.
              Assumption("positive inertia", sp.And(theta[1] > 0, theta[2] > 0, theta[0] * theta[1] > theta[2]**2),
                         "theta_2, theta_3 > 0, theta_1 theta_2 > theta_3^2"))
CLAIMS = (Claim("A1", BOUND, "V' <= -s^T K_D s + 0.2785 eps (k*_1 + k*_2)"),
          Claim("A1-no-gain-2", BOUND, "without joint 2's robust gain", expect="refuted", without=("robust gain 2",)))

# -- a finding: a C with the plant's C q' but M' - 2C not skew-symmetric (the law's C q_r' changes) ---
h = theta[2] * sp.sin(q2)
NOT_SKEW = sp.Matrix([[-2 * h * qdot2, -h * qdot2], [h * qdot1, 0]])  # NOT_SKEW q' = C q' (the same motion)
PLANT_NOT_SKEW = EulerLagrangePlant("two_link_arm_not_skew", time=t, q=(q1, q2), qdot=(qdot1, qdot2), mass=MASS,
                                    coriolis=NOT_SKEW, gravity=GRAVITY, theta=theta, parameters=PHYSICAL,
                                    true_values=PLANT.true_values)
WITHOUT_SKEW = manipulator_derivation(
    PLANT_NOT_SKEW,
    manipulator_law(name="two_link_arm_not_skew", title="the law with a C for which M' - 2C is not skew-symmetric",
                    source="docs/examples/two_link_arm.py", command=COMMAND, estimates=ESTIMATES,
                    design=tuple(DESIGN_VALUES)),
    estimates=ESTIMATES, hypotheses=HYPOTHESES,
    claims=(Claim("A1-no-skew", BOUND, "C with M' - 2C not skew-symmetric", expect="refuted"),),
)

CASE = manipulator_case(
    name="two_link_arm", title="Two-link arm with a dead zone per joint: robust adaptive Slotine-Li law",
    source="docs/examples/two_link_arm.py", plant=PLANT, command=COMMAND, estimates=ESTIMATES,
    reference=REFERENCE, filter_pole=lam, design_values=DESIGN_VALUES, dead_zones=DEAD_ZONES,
    bounds=BOUNDS, initial_state=INITIAL_STATE, hypotheses=HYPOTHESES, claims=CLAIMS,
    findings=(WITHOUT_SKEW,),
    # The claim's constant supply 0.2785 eps (k*_1 + k*_2), as gain^2 signal^2 with gain 1.
    extra_outputs={"robust_margin": sp.sqrt(KAPPA * eps * (k_star[0] + k_star[1]))},
    state_box={"q1": (-1.0, 1.0), "q2": (-1.0, 1.0), "qdot1": (-1.0, 1.0), "qdot2": (-1.0, 1.0)},
    horizons=Horizons(dt=1e-3, t_final=5.0, check=1.0),
    properties=("dissipation", "energy", "rate"),
    dissipation=Dissipation(rates=(("k_d1", "s_1"), ("k_d2", "s_2")), supply=("unit", "robust_margin"),
                            claim="A1: V' <= -s^T K_D s + 0.2785 eps (k*_1 + k*_2)"),
    property_values={"unit": 1.0},
    hypothesis_values={f"rho_{j + 1}": b.named_values(suffix=f"_{j + 1}")[f"rho_{j + 1}"] for j, b in enumerate(BOUNDS)},
)
