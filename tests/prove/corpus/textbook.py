"""A corpus of textbook Lyapunov derivations from outside the two papers, with mutants.

Each derivation states its textbook claim (``expect="proved"``) and two to four mutants: a claim
made too strong, a hypothesis dropped, a law with a sign flipped or a switch condition turned
round (``expect="refuted"``). Every mutant is false, every true claim holds; ``dzsym verify`` on
this file must prove exactly the first kind and refute exactly the second, each refutation with a
counterexample that ``tests/prove/test_corpus.py`` re-validates with its own sympy arithmetic.

Sources: Ioannou & Sun, *Robust Adaptive Control* (MRAC, sigma-modification, projection);
Narendra & Annaswamy (e-modification); Slotine & Li, *Applied Nonlinear Control* ch. 7 (sliding,
boundary layer); Khalil, *Nonlinear Systems* (backstepping, quadratic forms); Tao & Kokotovic,
*Adaptive Control of Systems with Actuator and Sensor Nonlinearities* (dead-zone inverse).

Run it: ``dzsym verify tests/prove/corpus/textbook.py``.
"""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from dzsym.derive.derivation import REFUTED, Assumption, Claim, Derivation
from dzsym.model.filtered_error import sat

R = REFUTED


def _real(names):
    return sp.symbols(names, real=True)


def _pos(names):
    return sp.symbols(names, positive=True)


def _with_rate(derivation, state, rate, claim_id, statement):
    """A mutant law: ``derivation`` with one rate changed and only the claim's own bound, expected refuted."""
    base = derivation.claims[0]
    mutant = derivation.with_rate(state, rate, name=f"{derivation.name}-{claim_id}")
    return mutant.with_claims(replace(base, id=claim_id, statement=statement, expect=R))


def mrac_scalar():
    e, kx, kr = _real("e kxt krt")  # tracking error, parameter errors
    x, r = _real("x r")  # plant state, reference: signals
    a_m, b, gamma = _pos("a_m b gamma")
    d = Derivation(
        name="mrac-scalar", title="Scalar MRAC (Ioannou & Sun 6.2)", source="Ioannou & Sun, sec. 6.2.2",
        dynamics={e: -a_m * e + b * (kx * x + kr * r), kx: -gamma * e * x, kr: -gamma * e * r},
        lyapunov=e**2 / 2 + b * (kx**2 + kr**2) / (2 * gamma), signals=(x, r), unknowns=(b,), design=(a_m, gamma),
        claims=(Claim("mrac", -a_m * e**2, "V' <= -a_m e^2"),
                Claim("mrac-too-strong", -2 * a_m * e**2, "V' <= -2 a_m e^2", expect=R)),
    )
    flipped = _with_rate(d, kx, gamma * e * x, "mrac-flipped-law", "the adaptive law with the wrong sign")
    no_b = replace(d, name="mrac-no-b", lyapunov=e**2 / 2 + (kx**2 + kr**2) / (2 * gamma),
                   claims=(Claim("mrac-V-without-b", -a_m * e**2, "V without the high-frequency gain b", expect=R),))
    return [d, flipped, no_b]


def sliding():
    s, dist = _real("s d")
    k, D, eta = _pos("k D eta")
    hyps = (Assumption("disturbance", sp.Abs(dist) <= D), Assumption("gain", k >= D + eta))
    d = Derivation(
        name="slotine-sliding", title="Sliding mode (Slotine & Li 7.1)", source="Slotine & Li, eq. 7.5",
        dynamics={s: -k * sp.sign(s) + dist}, lyapunov=s**2 / 2, signals=(dist,), unknowns=(D,),
        design=(k, eta), hypotheses=hyps,
        claims=(Claim("sliding", -eta * sp.Abs(s), "V' <= -eta |s| (the sliding condition)"),
                Claim("sliding-no-margin", -eta * sp.Abs(s), "with k >= D only", without=("gain",),
                      extra=(Assumption("gain without margin", k >= D),), expect=R),
                Claim("sliding-ignores-d", -k * sp.Abs(s), "V' <= -k |s|", expect=R)),
    )
    return [d]


def boundary_layer():
    s, dist = _real("s d")
    k, D, eta, phi = _pos("k D eta phi")
    hyps = (Assumption("disturbance", sp.Abs(dist) <= D), Assumption("gain", k >= D + eta))
    d = Derivation(
        name="boundary-layer", title="Boundary layer sat(s/phi) (Slotine & Li 7.2)", source="Slotine & Li, sec. 7.2",
        dynamics={s: -k * sat(s / phi) + dist}, lyapunov=s**2 / 2, signals=(dist,), unknowns=(D,),
        design=(k, eta, phi), hypotheses=hyps,
        claims=(Claim("layer", -eta * sp.Abs(s) + k * phi / 4, "V' <= -eta |s| + k phi/4"),
                Claim("layer-as-sign", -eta * sp.Abs(s), "the sliding condition inside the layer", expect=R),
                Claim("layer-eighth", -eta * sp.Abs(s) + k * phi / 8, "V' <= -eta |s| + k phi/8", expect=R)),
    )
    return [d]


def sigma_modification():
    e, th = _real("e thetat")
    w = sp.Symbol("w", real=True)
    theta = sp.Symbol("theta", real=True)
    a, gamma, sigma = _pos("a gamma sigma")
    d = Derivation(
        name="sigma-mod", title="sigma-modification (Ioannou & Sun 8.5)", source="Ioannou & Sun, eq. 8.5.9",
        dynamics={e: -a * e + th * w, th: -gamma * e * w - gamma * sigma * (th + theta)},
        lyapunov=e**2 / 2 + th**2 / (2 * gamma), signals=(w,), unknowns=(theta,), design=(a, gamma, sigma),
        claims=(Claim("sigma", -a * e**2 - sigma * th**2 / 2 + sigma * theta**2 / 2,
                      "V' <= -a e^2 - sigma thetat^2/2 + sigma theta^2/2"),
                Claim("sigma-no-residue", -a * e**2 - sigma * th**2 / 2, "without the sigma theta^2/2 term", expect=R)),
    )
    flipped = _with_rate(d, th, -gamma * e * w + gamma * sigma * (th + theta), "sigma-flipped",
                         "the leakage with the wrong sign")
    return [d, flipped]


def e_modification():
    e, th = _real("e thetat")
    w, theta = _real("w theta")
    a, gamma, nu = _pos("a gamma nu")
    d = Derivation(
        name="e-mod", title="e-modification (Narendra & Annaswamy 1987)", source="Narendra & Annaswamy, IEEE TAC 32",
        dynamics={e: -a * e + th * w, th: -gamma * e * w - gamma * nu * sp.Abs(e) * (th + theta)},
        lyapunov=e**2 / 2 + th**2 / (2 * gamma), signals=(w,), unknowns=(theta,), design=(a, gamma, nu),
        claims=(Claim("emod", -a * e**2 - nu * sp.Abs(e) * (th**2 - theta**2) / 2,
                      "V' <= -a e^2 - nu |e| (thetat^2 - theta^2)/2"),
                Claim("emod-no-residue", -a * e**2 - nu * sp.Abs(e) * th**2 / 2, "without the theta^2 term", expect=R),
                Claim("emod-as-sigma", -a * e**2, "V' <= -a e^2", expect=R)),
    )
    return [d]


def projection():
    e, thh = _real("e thetahat")
    w, theta = _real("w theta")
    a, gamma, theta_max = _pos("a gamma theta_max")
    hyps = (Assumption("parameter box", sp.Abs(theta) <= theta_max),)

    def proj(upper_active):
        return sp.Piecewise((0, sp.And(thh >= theta_max, upper_active)),
                            (0, sp.And(thh <= -theta_max, e * w < 0)), (gamma * e * w, True))

    d = Derivation(
        name="projection", title="Parameter projection (Ioannou & Sun 4.4)", source="Ioannou & Sun, sec. 4.4.4",
        dynamics={e: -a * e - (thh - theta) * w, thh: proj(e * w > 0)},
        lyapunov=e**2 / 2 + (thh - theta)**2 / (2 * gamma), signals=(w,), unknowns=(theta,),
        design=(a, gamma, theta_max), hypotheses=hyps,
        claims=(Claim("proj", -a * e**2, "V' <= -a e^2 with the projection"),
                Claim("proj-no-box", -a * e**2, "without |theta| <= theta_max", without=("parameter box",),
                      expect=R)),
    )
    turned = _with_rate(d, thh, proj(e * w < 0), "proj-turned", "the upper switch on the wrong sign of e w")
    return [d, turned]


def backstepping():
    z1, z2, dist = _real("z1 z2 d")
    c1, c2, k, D = _pos("c1 c2 k D")
    hyps = (Assumption("disturbance", sp.Abs(dist) <= D), Assumption("robust gain", k >= D))
    d = Derivation(
        name="backstepping-2", title="Backstepping, second order (Khalil 14.3)", source="Khalil, sec. 14.3",
        dynamics={z1: -c1 * z1 + z2, z2: -z1 - c2 * z2 + dist - k * sp.sign(z2)},
        lyapunov=(z1**2 + z2**2) / 2, signals=(dist,), unknowns=(D,), design=(c1, c2, k), hypotheses=hyps,
        claims=(Claim("backstep", -c1 * z1**2 - c2 * z2**2, "V' <= -c1 z1^2 - c2 z2^2"),
                Claim("backstep-no-gain", -c1 * z1**2 - c2 * z2**2, "without k >= D", without=("robust gain",),
                      expect=R)),
    )
    uncancelled = _with_rate(d, z2, -c2 * z2 + dist - k * sp.sign(z2), "backstep-uncancelled",
                             "the cross term z1 not cancelled")
    return [d, uncancelled]


def dead_zone_inverse():
    s, u_d = _real("s u_d")
    k, m, b_r, b_l = _pos("k m b_r b_l")

    def dead_zone(v):
        return sp.Piecewise((m * (v - b_r), v >= b_r), (m * (v + b_l), v <= -b_l), (0, True))

    def inverse(u, right):
        return sp.Piecewise((u / m + right, u > 0), (u / m - b_l, u < 0), (0, True))

    def derivation(name, v, claims):
        return Derivation(
            name=name, title="Dead-zone inverse (Tao & Kokotovic 1994)", source="Tao & Kokotovic, IEEE TAC 39",
            dynamics={s: -k * s + dead_zone(v) - u_d}, lyapunov=s**2 / 2, signals=(u_d,),
            unknowns=(m, b_r, b_l), design=(k,), claims=claims)

    exact = derivation("dz-inverse", inverse(u_d, b_r),
                       (Claim("dzinv", -k * s**2, "V' <= -k s^2: the inverse cancels the dead zone"),
                        Claim("dzinv-too-strong", -2 * k * s**2, "V' <= -2 k s^2", expect=R)))
    wrong = derivation("dz-inverse-no-break", inverse(u_d, 0),
                       (Claim("dzinv-no-breakpoint", -k * s**2, "the inverse without the right breakpoint",
                              expect=R),))
    return [exact, wrong]


def min_max():
    s = sp.Symbol("s", real=True)
    k, U = _pos("k U")
    d = Derivation(
        name="min-max", title="Saturated linear feedback with Min/Max (Khalil ex. 14.7)", source="Khalil, sec. 14.1",
        dynamics={s: -sp.Min(sp.Max(k * s, -U), U)}, lyapunov=s**2 / 2, design=(k, U),
        claims=(Claim("minmax", -sp.Min(k * s**2, U * sp.Abs(s)), "V' <= -min(k s^2, U |s|)"),
                Claim("minmax-linear", -k * s**2, "V' <= -k s^2 (forgets the saturation)", expect=R),
                Claim("minmax-max", -sp.Max(k * s**2, U * sp.Abs(s)), "V' <= -max(k s^2, U |s|)", expect=R)),
    )
    return [d]


def heaviside_switch():
    s = sp.Symbol("s", real=True)
    k1, k2, delta = _pos("k1 k2 delta")
    gain = k1 + k2 * sp.Heaviside(sp.Abs(s) - delta)
    d = Derivation(
        name="heaviside-switch", title="A gain switched on outside |s| < delta", source="a textbook gain schedule",
        dynamics={s: -gain * s}, lyapunov=s**2 / 2, design=(k1, k2, delta),
        claims=(Claim("switch", -k1 * s**2, "V' <= -k1 s^2"),
                Claim("switch-high-gain", -(k1 + k2) * s**2, "V' <= -(k1 + k2) s^2", expect=R),
                Claim("switch-at-surface", -(k1 + k2 * sp.Heaviside(sp.Abs(s) - delta, 1)) * s**2,
                      "with Heaviside(0) = 1: false exactly on |s| = delta", expect=R)),
    )
    return [d]


def rational_bound():
    x = sp.Symbol("x", real=True)
    k = sp.Symbol("k", positive=True)
    d = Derivation(
        name="rational", title="A rational damping x' = -k x/(1 + x^2)", source="Khalil, ex. 4.2",
        dynamics={x: -k * x / (1 + x**2)}, lyapunov=x**2 / 2, design=(k,),
        claims=(Claim("rational", -k * x**2 / (2 * (1 + x**2)), "V' <= -k x^2/(2 (1 + x^2))"),
                Claim("rational-quadratic", -k * x**2 / 2, "V' <= -k x^2/2 (only near 0)", expect=R),
                Claim("rational-bounded", -k + k / (1 + x**2) / 2, "V' <= -k + k/(2(1 + x^2))", expect=R)),
    )
    return [d]


def sos_cross_term():
    x1, x2 = _real("x1 x2")
    d = Derivation(
        name="sos-cross", title="A quadratic form with a cross term (Khalil ex. 4.6)", source="Khalil, sec. 4.3",
        dynamics={x1: -x1 + x2, x2: -x1 - x2}, lyapunov=x1**2 + x1 * x2 + x2**2,
        claims=(Claim("sos", -(x1**2 + x2**2) / 2, "V' <= -(x1^2 + x2^2)/2"),
                Claim("sos-tight", -x1**2 - 0.5 * x2**2, "V' <= -x1^2 - 0.5 x2^2 (semidefinite, tight)"),
                Claim("sos-too-strong", -(x1**2 + x2**2), "V' <= -(x1^2 + x2^2)", expect=R),
                Claim("sos-indefinite", -x1**2 - 0.6 * x2**2, "V' <= -x1^2 - 0.6 x2^2", expect=R)),
    )
    return [d]


BUILDERS = (mrac_scalar, sliding, boundary_layer, sigma_modification, e_modification, projection, backstepping,
            dead_zone_inverse, min_max, heaviside_switch, rational_bound, sos_cross_term)


def derivations() -> list:
    """Every corpus derivation (the loader's entry point)."""
    return [d for build in BUILDERS for d in build()]
