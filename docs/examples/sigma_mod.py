"""A mass-spring-damper with a dead zone under a sigma-modification law, claiming ultimate boundedness.

    plant   x'' = -a_1 x - a_2 x' + b u,   u = D(v) = m v + d(v),   |d| <= rho,   m >= m_min
    law     v = -k_d s + thetahat^T Y + phihat u_fd,   s = lambda x_tilde + x_tilde',   Y = (x, x')
            thetahat_i' = -gamma Y_i s - gamma sigma thetahat_i,   phihat' = -eta u_fd s - eta sigma phihat
    V       s^2/(2 b m) + |thetahat - a/(b m)|^2/(2 gamma) + (phihat - 1/(b m))^2/(2 eta)
    claims  G1a: V' <= W1 = -k_d s^2/2 - sigma/2 (|theta_tilde|^2 + phi_tilde^2) + sigma/2 (|theta|^2 + phi^2)
                 + rho^2/(2 k_d m_min^2)   (Young's inequality on s d/m and on each leakage term)
            G1b: W1 <= -c0 V + d0,   c0 = min(k_d b m, sigma gamma, sigma eta)
            G1:  V' <= -c0 V + d0, stated directly; G1-chain: the same, from G1a and G1b
            G2:  V' <= -k_d s^2/2 + d0, from G1a (a second inequality the runs check)

There is no robust term: the dead zone's d(v) is not cancelled but bounded, and the leakage
(sigma) keeps the estimates bounded without projection. What is proved is not V' <= 0 but
ultimate boundedness: by the comparison lemma V(t) <= V(0) e^{-c0 t} + (d0/c0)(1 - e^{-c0 t}),
so V is ultimately below d0/c0, and so is every term of V (the level sets of each signal).
"""

from dataclasses import replace

import sympy as sp

from dzsym import (
    AdaptiveLaw,
    Assumption,
    Case,
    Claim,
    DeadZone,
    DeadZoneBounds,
    Derivation,
    Dissipation,
    Example,
    Horizons,
    PlantA,
    adaptive_lyapunov,
    class_a_closed_loop,
    class_a_dynamics,
    class_a_signals,
)

# -- the plant: mass 1/b, spring a_1/b, damper a_2/b (the controller never sees them) --------------
t, x1, x2 = sp.symbols("t x1 x2", real=True)
a1, a2 = sp.symbols("a_1 a_2", real=True)
b = sp.Symbol("b", positive=True)
PLANT = PlantA("mass_spring_damper", states=(x1, x2), coefficients=(a1, a2), regressors=(x1, x2), gain=b, time=t)
EXAMPLE = Example(
    name="sigma_mod", source="docs/examples/sigma_mod.py", plant=PLANT,
    true_values={a1: 2.0, a2: 0.5, b: 1.0},
    dead_zone=DeadZone(b_r=0.3, b_l=-0.25, m_r=1.0),
    bounds=DeadZoneBounds(b_r=(0.1, 0.4), b_l=(-0.4, -0.1), m=(0.8, 1.2)),
    reference=sp.sin(t), initial_state=(0.5, 0.0),
    state_box={"x1": (-1.0, 1.0), "x2": (-1.0, 1.0)},
    horizons=Horizons(dt=1e-3, t_final=10.0, check=2.0),
)

# -- the law, written once in signal symbols ----------------------------------------------------------
SIGNALS = class_a_signals(2)
s, u_fd, Y, d = SIGNALS.s, SIGNALS.u_fd, SIGNALS.Y, SIGNALS.d
k_d, gamma, eta, sigma, lam = sp.symbols("k_d gamma eta sigma lambda", positive=True)
thetahat = sp.symbols("thetahat_1 thetahat_2", real=True)
phihat = sp.Symbol("phihat", real=True)

LAW = AdaptiveLaw(
    name="sigma_mod", title="Sigma-modification law for a mass-spring-damper with a dead zone",
    source="docs/examples/sigma_mod.py", plant_class="A",
    command=-k_d * s + sum(th * y for th, y in zip(thetahat, Y)) + phihat * u_fd,
    # Each leakage term written as a term of its own: the one sigma-modification adds to the gradient law.
    estimates={**{th: -gamma * y * s - gamma * sigma * th for th, y in zip(thetahat, Y)},
               phihat: -eta * u_fd * s - eta * sigma * phihat},
    design=(k_d, gamma, eta, sigma, lam),
)
DESIGN_VALUES = {k_d: 4.0, gamma: 2.0, eta: 2.0, sigma: 0.5, lam: 2.0}

m, m_min, rho = sp.symbols("m m_min rho", positive=True)
theta = tuple(a / (b * m) for a in PLANT.coefficients)
phi = 1 / (b * m)


def lyapunov(slope):
    return adaptive_lyapunov(PLANT, s, thetahat, phihat, gamma, eta, slope)


V = lyapunov(m)
#: The decay rate and the offset of the claimed bound, as the paper writes them.
c0 = sp.Min(k_d * b * m, sigma * gamma, sigma * eta)
d0 = sigma / 2 * (sum(th**2 for th in theta) + phi**2) + rho**2 / (2 * k_d * m_min**2)
W1 = (-k_d * s**2 / 2 - sigma / 2 * (sum((th - tr) ** 2 for th, tr in zip(thetahat, theta)) + (phihat - phi) ** 2)
      + sigma / 2 * (sum(th**2 for th in theta) + phi**2) + rho**2 / (2 * k_d * m_min**2))


def derivation(law=LAW):
    return Derivation(
        name="sigma_mod", title=law.title, source=law.source,
        dynamics=class_a_dynamics(law, PLANT, SIGNALS, m),
        lyapunov=V,
        signals=SIGNALS.all, unknowns=(a1, a2, b, m), design=(k_d, gamma, eta, sigma, m_min, rho),
        hypotheses=(Assumption("disturbance bound", sp.Abs(d) <= rho, "|d(v)| <= rho"),
                    Assumption("slope bound", m >= m_min, "m >= m_min")),
        claims=(Claim("G1a", W1, "V' <= W1 (Young's inequality on s d/m and on the leakage terms)"),
                Claim("G1b", -c0 * V + d0, "W1 <= -c0 V + d0", lhs=W1),
                Claim("G1", -c0 * V + d0, "V' <= -c0 V + d0 (ultimate boundedness)"),
                Claim("G1-chain", -c0 * V + d0, "V' <= -c0 V + d0, from G1a and G1b", follows=("G1a", "G1b")),
                Claim("G2", -k_d * s**2 / 2 + d0, "V' <= -k_d s^2/2 + d0, from G1a", follows=("G1a",))),
    )


def closed_loop(law=LAW):
    return class_a_closed_loop(law, EXAMPLE, SIGNALS, lam=lam, eps=None, lyapunov_terms=lyapunov, slope=m,
                               design_values=DESIGN_VALUES,
                               initial_estimates={thetahat[0]: -2.0, thetahat[1]: 2.0, phihat: -1.0})


def rebuild(law):
    """The case built from another law: ``dzsym mutate`` edits the law once and both stages see it."""
    return replace(CASE, derivations=(derivation(law),), loop=closed_loop(law), law=law)


# -- the claim in the loop's names: c0 and d0 at the true plant and slope, the known bounds -----------
LOOP = closed_loop()
m_true = next(p for p in LOOP.parameters if str(p) == "m_r")
ALONG_LOOP = {m: m_true, m_min: EXAMPLE.bounds.named_values()["m_min"], rho: EXAMPLE.bounds.named_values()["rho"]}

CASE = Case(
    name="sigma_mod", title=LAW.title, source=LAW.source,
    derivations=(derivation(),),
    loop=LOOP,
    bounds=EXAMPLE.bounds, state_box=EXAMPLE.state_box, horizons=EXAMPLE.horizons,
    # Estimates start far from the truth too: V(0) above its ultimate bound d0/c0, so the comparison
    # lemma's bound decays and an estimate that does not (no leakage) shows.
    estimate_box=(-4.0, 4.0),
    # Two inequalities, each checked along runs: G1's (the plain names) and G2's (named @G2).
    properties=("bounded", "dissipation", "energy", "rate", "ultimate", "rate@G2", "dissipation@G2"),
    dissipation=(Dissipation(rates=(), decay="c0", offset="d0", claim="G1: V' <= -c0 V + d0"),
                 Dissipation(rates=(("k_d_half", "s"),), offset="d0", claim="G2: V' <= -k_d s^2/2 + d0")),
    property_values={"c0": c0.xreplace(ALONG_LOOP), "d0": d0.xreplace(ALONG_LOOP), "k_d_half": k_d / 2},
    hypothesis_values=EXAMPLE.bounds.named_values(),
    law=LAW,
    rebuild=rebuild,
)
