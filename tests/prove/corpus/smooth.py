"""A corpus of textbook claims with smooth functions (sin, cos, exp, log, tanh, atan, sqrt), with false variants.

Each derivation states true claims (``expect="proved"``) and false variants (``expect="refuted"``),
each labelled in its statement by how it is known: a hand proof (``proof: ...``) or a witness point
where the variant fails (``witness: ...``). Four kinds, as ``docs/CORPUS.md`` tabulates:

- **facts**: proved from the facts dzsym supplies (a range, an identity, a monotonicity or sign fact,
  Polycarpou and Ioannou's tanh lemma), or by sympy when the chain rule cancels the functions;
- **enclosures**: true only on a box where the facts are too weak; decided by the branch and bound on
  arb enclosures (with the Taylor form at the origin);
- **domain**: true only where defined (a log or sqrt barrier);
- **false**: every variant is refuted with a counterexample confirmed by an enclosure, and
  ``tests/prove/test_smooth_corpus.py`` re-validates each one with mpmath's interval arithmetic.

Sources: Khalil, *Nonlinear Systems* 3rd ed. (pendulum energy, examples 4.3-4.4; polar coordinates,
sec. 2.6); Krstic, Kanellakopoulos and Kokotovic, *Nonlinear and Adaptive Control Design* (integrator
backstepping, sec. 2.3.1; nonlinear damping, sec. 2.5); Ge and Wang's tanh-based robust terms with
Polycarpou and Ioannou's lemma (Polycarpou & Ioannou 1996, lemma 1); Tee, Ge and Tay 2009 (barrier
Lyapunov function); Volterra's first integral of the Lotka-Volterra system.

Run it: ``dzsym verify tests/prove/corpus/smooth.py``.
"""

from __future__ import annotations

import sympy as sp

from dzsym.derive.derivation import REFUTED, Assumption, Claim, Derivation

R = REFUTED
KAPPA = sp.Rational(2785, 10000)


def _real(names):
    return sp.symbols(names, real=True)


def _pos(names):
    return sp.symbols(names, positive=True)


def pendulum():
    """Khalil ex. 4.3-4.4: the pendulum's energy; the sin terms cancel through the chain rule."""
    x1, x2 = _real("x1 x2")
    g, l, b = _pos("g l b")
    energy = (g / l) * (1 - sp.cos(x1)) + x2**2 / 2
    friction = Derivation(
        name="khalil-pendulum", title="Pendulum with friction (Khalil ex. 4.4)", source="Khalil, example 4.4",
        dynamics={x1: x2, x2: -(g / l) * sp.sin(x1) - b * x2}, lyapunov=energy, design=(g, l, b),
        claims=(Claim("pendulum-friction", -b * x2**2, "V' <= -b x2^2 (proof: the sin terms cancel)"),
                Claim("pendulum-too-strong", -b * x2**2 - x1**2 / 100, "V' <= -b x2^2 - x1^2/100 "
                      "(witness: x1 = 1, x2 = 0, where V' = 0)", expect=R)),
    )
    frictionless = Derivation(
        name="khalil-pendulum-frictionless", title="Pendulum without friction (Khalil ex. 4.3)",
        source="Khalil, example 4.3", dynamics={x1: x2, x2: -(g / l) * sp.sin(x1)}, lyapunov=energy, design=(g, l),
        claims=(Claim("pendulum-conservative", sp.S.Zero, "V' <= 0 (proof: V' = 0 identically)"),
                Claim("pendulum-conservative-decays", -x2**2 / 10, "V' <= -x2^2/10 (witness: x2 = 1)", expect=R)),
    )
    wrong_sign = Derivation(
        name="khalil-pendulum-wrong-energy", title="Pendulum with the energy's sign turned",
        source="Khalil, example 4.4, mutated", dynamics={x1: x2, x2: -(g / l) * sp.sin(x1) - b * x2},
        lyapunov=-(g / l) * (1 - sp.cos(x1)) + x2**2 / 2, design=(g, l, b),
        claims=(Claim("pendulum-wrong-energy", -b * x2**2, "V' <= -b x2^2 with V = -(g/l)(1 - cos x1) + x2^2/2 "
                      "(witness: V' - W = -2 (g/l) x2 sin x1 > 0 at x1 = 1, x2 = -1)", expect=R),),
    )
    return [friction, frictionless, wrong_sign]


def scalar_smooth_feedback():
    """Scalar loops x' = -f(x) with V = x^2/2: the sign facts of tanh, atan, exp."""
    x = sp.Symbol("x", real=True)
    k = sp.Symbol("k", positive=True)
    out = []
    for name, f, statement, strong, witness in (
        ("tanh", sp.tanh(x), "tanh sign: x tanh x >= 0", -k * x**2, "x = 10: tanh 10 < 10"),
        ("atan", sp.atan(x), "atan sign: x atan x >= 0", -k * x**2 / 2, "x = 10: atan 10 < 5"),
        ("exp", sp.exp(x) - 1, "exp sign: x (e^x - 1) >= 0", -k * x**2, "x = -1: 1 - e^-1 < 1"),
    ):
        out.append(Derivation(
            name=f"smooth-feedback-{name}", title=f"x' = -k f(x) with f = {f}", source="Khalil, sec. 4.1 (scalar)",
            dynamics={x: -k * f}, lyapunov=x**2 / 2, design=(k,),
            claims=(Claim(f"{name}-decreasing", sp.S.Zero, f"V' <= 0 (proof: {statement})"),
                    Claim(f"{name}-too-strong", strong, f"V' <= {strong} (witness: {witness})", expect=R)),
        ))
    return out


def polar():
    """Khalil sec. 2.6: x1 = r cos(theta), x2 = r sin(theta); the identity sin^2 + cos^2 = 1."""
    r, theta = _real("r theta")
    c = sp.Symbol("c", positive=True)
    return [Derivation(
        name="khalil-polar", title="Polar coordinates (Khalil sec. 2.6)", source="Khalil, sec. 2.6",
        dynamics={r: -c * r}, lyapunov=r**2 / 2, design=(c,), signals=(theta,),
        claims=(Claim("polar-norm", r**2, "x1^2 + x2^2 <= r^2 (proof: sin^2 + cos^2 = 1)",
                      lhs=(r * sp.cos(theta))**2 + (r * sp.sin(theta))**2),
                Claim("polar-norm-half", r**2 / 2, "x1^2 + x2^2 <= r^2/2 (witness: r = 1)",
                      lhs=(r * sp.cos(theta))**2 + (r * sp.sin(theta))**2, expect=R)),
    ), Derivation(
        name="heading-cone", title="A heading within 60 degrees: a hypothesis on cos",
        source="Khalil, sec. 2.6 (polar coordinates), a hypothesis written with cos",
        dynamics={r: -c * r}, lyapunov=r**2 / 2, design=(c,), signals=(theta,),
        hypotheses=(Assumption("heading", sp.cos(theta) >= sp.Rational(1, 2), "cos(theta) >= 1/2"),),
        claims=(Claim("heading-cone", sp.Rational(3, 4), "sin^2 theta <= 3/4 (proof: sin^2 = 1 - cos^2)",
                      lhs=sp.sin(theta)**2),
                Claim("heading-cone-half", sp.Rational(1, 2), "sin^2 theta <= 1/2 (witness: theta = 1, "
                      "cos 1 = 0.54)", lhs=sp.sin(theta)**2, expect=R)),
    )]


def backstepping():
    """KKK sec. 2.3.1: integrator backstepping for x1' = theta sin(x1) + x2, x2' = u; the chain rule takes
    the derivative of the virtual control (with cos x1)."""
    x1, x2 = _real("x1 x2")
    c1, c2, theta = _pos("c1 c2 theta")
    alpha = -c1 * x1 - theta * sp.sin(x1)
    z2 = x2 - alpha
    x1_rate = theta * sp.sin(x1) + x2
    alpha_rate = sp.diff(alpha, x1) * x1_rate
    u = -c2 * z2 - x1 + alpha_rate
    correct = Derivation(
        name="kkk-backstepping-sin", title="Integrator backstepping with sin (KKK 2.3.1)", source="KKK, sec. 2.3.1",
        dynamics={x1: x1_rate, x2: u}, lyapunov=x1**2 / 2 + z2**2 / 2, design=(c1, c2), unknowns=(theta,),
        claims=(Claim("backstepping-sin", -c1 * x1**2 - c2 * z2**2, "V' <= -c1 z1^2 - c2 z2^2 "
                      "(proof: z2' = -c2 z2 - z1 by construction)"),),
    )
    forgot = Derivation(
        name="kkk-backstepping-sin-no-cos", title="Backstepping with the virtual control's derivative as -c1 x1'",
        source="KKK, sec. 2.3.1, mutated", dynamics={x1: x1_rate, x2: -c2 * z2 - x1 - c1 * x1_rate},
        lyapunov=x1**2 / 2 + z2**2 / 2, design=(c1, c2), unknowns=(theta,),
        claims=(Claim("backstepping-sin-no-cos", -c1 * x1**2 - c2 * z2**2, "u without theta cos(x1) x1' "
                      "(witness: x1 = 1, x2 = 1, theta = 1: the residual is -theta cos x1 x1' z2 != 0)", expect=R),),
    )
    return [correct, forgot]


def nonlinear_damping():
    """KKK sec. 2.5: nonlinear damping -kappa phi^2 x with phi = sin x against a bounded disturbance."""
    x, d = _real("x d")
    c, kappa = _pos("c kappa")
    phi = sp.sin(x)
    return [Derivation(
        name="kkk-nonlinear-damping", title="Nonlinear damping with phi = sin x (KKK 2.5)", source="KKK, sec. 2.5",
        dynamics={x: -c * x - kappa * phi**2 * x + phi * d}, lyapunov=x**2 / 2, signals=(d,), design=(c, kappa),
        claims=(Claim("damping", -c * x**2 + d**2 / (4 * kappa), "V' <= -c x^2 + d^2/(4 kappa) "
                      "(proof: complete the square in x sin x)"),
                Claim("damping-too-strong", -c * x**2 + d**2 / (8 * kappa), "d^2/(8 kappa) "
                      "(witness: x sin x = d/(2 kappa))", expect=R)),
    )]


def tanh_robust():
    """Ge and Wang's smooth robust term rho tanh(rho s/eps) with Polycarpou and Ioannou's lemma."""
    s, d = _real("s d")
    k, rho, eps = _pos("k rho epsilon")
    hyps = (Assumption("disturbance", sp.Abs(d) <= rho, "|d| <= rho"),)
    robust = Derivation(
        name="ge-wang-tanh", title="Robust term rho tanh(rho s/eps) (Ge and Wang)", source="Ge & Wang; "
        "Polycarpou & Ioannou 1996, lemma 1", dynamics={s: -k * s + d - rho * sp.tanh(rho * s / eps)},
        lyapunov=s**2 / 2, signals=(d,), design=(k, rho, eps), hypotheses=hyps,
        claims=(Claim("tanh-lemma", -k * s**2 + KAPPA * eps, "V' <= -k s^2 + 0.2785 eps (proof: |a| - a tanh a "
                      "<= 0.2785 with a = rho s/eps)"),
                Claim("tanh-lemma-constant", -k * s**2 + eps / 10, "0.1 eps (witness: rho s/eps = 0.64, "
                      "d = rho: |a| - a tanh a = 0.278 there)", expect=R)),
    )
    unscaled = Derivation(
        name="ge-wang-tanh-unscaled", title="The robust term as rho tanh(s/eps), the lemma's constant without rho",
        source="Ge & Wang, mutated", dynamics={s: -k * s + d - rho * sp.tanh(s / eps)}, lyapunov=s**2 / 2,
        signals=(d,), design=(k, rho, eps), hypotheses=hyps,
        claims=(Claim("tanh-lemma-unscaled", -k * s**2 + KAPPA * eps, "0.2785 eps, where 0.2785 rho eps holds "
                      "(witness: rho = 10, s/eps = 0.64, d = rho)", expect=R),),
    )
    return [robust, unscaled]


def stribeck():
    """A Stribeck friction force smoothed by tanh dissipates: exp > 0 and the tanh sign fact."""
    v = sp.Symbol("v", real=True)
    b, f_c, f_s, v_s, eps = _pos("b F_c F_s v_s epsilon")
    force = (f_c + (f_s - f_c) * sp.exp(-(v / v_s)**2)) * sp.tanh(v / eps)
    hyps = (Assumption("static above Coulomb", f_s >= f_c, "F_s >= F_c"),)
    return [Derivation(
        name="stribeck-tanh", title="Viscous and Stribeck friction, smoothed", source="Olsson et al. 1998 "
        "(Stribeck curve); the tanh smoothing of the sign", dynamics={v: -b * v - force}, lyapunov=v**2 / 2,
        design=(b, eps), unknowns=(f_c, f_s, v_s), hypotheses=hyps,
        claims=(Claim("stribeck-dissipates", -b * v**2, "V' <= -b v^2 (proof: exp > 0, v tanh(v/eps) >= 0)"),
                Claim("stribeck-coulomb-everywhere", -b * v**2 - f_c * sp.Abs(v), "V' <= -b v^2 - F_c |v| "
                      "(witness: v = eps/10: tanh(v/eps) < 1)", expect=R)),
    )]


def atan_range():
    """atan's range: |atan x| < pi/2."""
    x = sp.Symbol("x", real=True)
    return [Derivation(
        name="atan-range", title="The range of atan", source="range of atan", dynamics={x: -x}, lyapunov=x**2 / 2,
        hypotheses=(Assumption("box", sp.Abs(x) <= 100, "|x| <= 100"),),
        claims=(Claim("atan-below-half-pi", sp.Rational(15708, 10000), "atan x <= 1.5708 (proof: atan < pi/2)",
                      lhs=sp.atan(x)),
                Claim("atan-below-one-and-half", sp.Rational(3, 2), "atan x <= 1.5 (witness: x = 75, beyond the "
                      "falsifier's draws: found by the branch and bound)", lhs=sp.atan(x), expect=R)),
    )]


def enclosures():
    """Claims true only on a box, where the facts are too weak: the branch and bound decides them."""
    x = sp.Symbol("x", real=True)
    inside = Assumption("box", sp.Abs(x) <= 3, "|x| <= 3")
    wider = Assumption("box", sp.Abs(x) <= 4, "|x| <= 4")
    sine = Derivation(
        name="enclosure-sine-damping", title="x' = -sin x with V = x^2/2 on |x| <= 3",
        source="Khalil, sec. 4.1 (region of attraction of x' = -sin x)", dynamics={x: -sp.sin(x)},
        lyapunov=x**2 / 2, hypotheses=(inside,),
        claims=(Claim("sine-damping-box", sp.S.Zero, "V' <= 0 on |x| <= 3 (proof: sin x has the sign of x on "
                      "|x| < pi; the facts give it only for x^2 <= 6)"),
                Claim("sine-damping-wider", sp.S.Zero, "on |x| <= 4 (witness: x = 3.5, sin 3.5 < 0)",
                      without=("box",), extra=(wider,), expect=R)),
    )
    energy = Derivation(
        name="enclosure-pendulum-quadratic", title="The pendulum's energy above a quadratic on |x| <= 3",
        source="Khalil, example 4.3 (V positive definite on |x1| < pi)", dynamics={x: -x}, lyapunov=x**2 / 2,
        hypotheses=(inside,),
        claims=(Claim("one-minus-cos-quadratic", sp.S.Zero, "x^2/5 - (1 - cos x) <= 0 on |x| <= 3 (proof: "
                      "1 - cos x >= 2 x^2/pi^2 on |x| <= pi)", lhs=x**2 / 5 - (1 - sp.cos(x))),
                Claim("one-minus-cos-quadratic-wider", sp.S.Zero, "on |x| <= 3.3 (witness: x = 3.3)",
                      lhs=x**2 / 5 - (1 - sp.cos(x)), without=("box",),
                      extra=(Assumption("box", sp.Abs(x) <= sp.Rational(33, 10)),), expect=R)),
    )
    exponential = Derivation(
        name="enclosure-exp-quadratic", title="e^x below 1 + x + x^2 on |x| <= 1", source="Taylor's theorem",
        dynamics={x: -x}, lyapunov=x**2 / 2, hypotheses=(Assumption("box", sp.Abs(x) <= 1),),
        claims=(Claim("exp-quadratic", sp.S.Zero, "e^x - 1 - x - x^2 <= 0 on |x| <= 1 (proof: e - 3 < 0 and the "
                      "only critical point in [-1, 1] is 0)", lhs=sp.exp(x) - 1 - x - x**2),
                Claim("exp-quadratic-wider", sp.S.Zero, "on |x| <= 2 (witness: x = 2, e^2 > 7)",
                      lhs=sp.exp(x) - 1 - x - x**2, without=("box",), extra=(Assumption("box", sp.Abs(x) <= 2),),
                      expect=R)),
    )
    return [sine, energy, exponential]


def barriers():
    """Claims true only where defined: a log barrier Lyapunov function, a log and a sqrt inequality."""
    z, x = _real("z x")
    k, kb = _pos("k k_b")
    blf = Derivation(
        name="tee-ge-tay-blf", title="Barrier Lyapunov function (Tee, Ge and Tay 2009)",
        source="Tee, Ge & Tay 2009, eq. (9)", dynamics={z: -k * z * (kb**2 - z**2)},
        lyapunov=sp.log(kb**2 / (kb**2 - z**2)) / 2, design=(k, kb),
        claims=(Claim("blf", -k * z**2, "V' <= -k z^2 where V is defined, |z| < k_b "
                      "(proof: V' = z z'/(k_b^2 - z^2))"),
                Claim("blf-too-strong", -2 * k * z**2, "V' <= -2 k z^2 (witness: z = k_b/2)", expect=R)),
    )
    log_bound = Derivation(
        name="log-one-minus", title="log(1 - x^2) <= -x^2 where defined", source="concavity of log",
        dynamics={x: -x}, lyapunov=x**2 / 2,
        claims=(Claim("log-one-minus", -x**2, "log(1 - x^2) <= -x^2 for |x| < 1 (proof: log u <= u - 1)",
                      lhs=sp.log(1 - x**2)),
                Claim("log-one-minus-twice", -2 * x**2, "log(1 - x^2) <= -2 x^2 (witness: x = 1/2, "
                      "log(3/4) = -0.288 > -0.5)", lhs=sp.log(1 - x**2), expect=R)),
    )
    root = Derivation(
        name="sqrt-decay", title="x' = -sqrt(x), defined for x >= 0", source="a finite-time decay (Bhat & "
        "Bernstein 2000, with V = x)", dynamics={x: -sp.sqrt(x)}, lyapunov=x,
        claims=(Claim("sqrt-decay", sp.S.Zero, "V' <= 0 where defined (proof: sqrt >= 0)"),
                Claim("sqrt-decay-linear", -x, "V' <= -x (witness: x = 4, sqrt 4 < 4)", expect=R)),
    )
    huber = Derivation(
        name="sqrt-huber", title="V = sqrt(1 + x^2) - 1 along x' = -x sqrt(1 + x^2)", source="a pseudo-Huber "
        "Lyapunov function", dynamics={x: -x * sp.sqrt(1 + x**2)}, lyapunov=sp.sqrt(1 + x**2) - 1,
        claims=(Claim("huber", -x**2, "V' <= -x^2 (proof: V' = -x^2 by the chain rule)"),
                Claim("huber-too-strong", -2 * x**2, "V' <= -2 x^2 (witness: x = 1)", expect=R)),
    )
    return [blf, log_bound, root, huber]


def volterra():
    """Volterra's first integral of the Lotka-Volterra system: V' = 0; log x <= x - 1 makes V >= 0."""
    x, y = _pos("x y")
    a, b, c, d = _pos("alpha beta gamma delta")
    first_integral = d * x - c * sp.log(x) + b * y - a * sp.log(y)
    conserved = Derivation(
        name="lotka-volterra", title="Lotka-Volterra's first integral", source="Volterra 1931; Khalil ex. 2.?",
        dynamics={x: x * (a - b * y), y: y * (d * x - c)}, lyapunov=first_integral, design=(a, b, c, d),
        claims=(Claim("volterra-conserved", sp.S.Zero, "V' <= 0 (proof: V' = 0 identically)"),
                Claim("volterra-decays", -x / 100, "V' <= -x/100 (witness: any point)", expect=R),
                Claim("volterra-tangent", x - 1, "log x <= x - 1 (proof: concavity)", lhs=sp.log(x)),
                Claim("volterra-tangent-half", (x - 1) / 2, "log x <= (x - 1)/2 (witness: x = 2)", lhs=sp.log(x),
                      expect=R)),
    )
    return [conserved]


def derivations():
    return [*pendulum(), *scalar_smooth_feedback(), *polar(), *backstepping(), *nonlinear_damping(),
            *tanh_robust(), *stribeck(), *atan_range(), *enclosures(), *barriers(), *volterra()]
