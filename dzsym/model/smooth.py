"""The smooth functions a derivation may use, and the facts about them that the provers are given.

The provers decide polynomial (and rational) arithmetic; a derivation may also write ``sin``,
``cos``, ``tan``, ``exp``, ``log``, ``tanh``, ``atan``, ``sqrt`` and rational powers. Each
application ``f(a)`` in a claim is *abstracted*: replaced by a fresh real variable ``y`` and
constrained by the facts of this table about ``y = f(a)`` (:func:`abstract`). A fact is a true
statement of real analysis with its name and source, so a claim the solvers prove from the facts
holds for the real functions; a counterexample the solvers find on the abstraction may not (``y``
is only constrained, not computed), and is reported only after an enclosure of the real residual
confirms it (:mod:`dzsym.prove.enclosure`).

Notes
-----
* ``tan(a)`` is read as ``sin(a)/cos(a)``: the same function, whose pole is then a vanishing
  denominator, which every prover already honours.
* ``log(a)``, ``sqrt(a)`` and ``a**(p/q)`` are defined only for ``a > 0`` (``a >= 0`` for a
  positive power): a claim is decided where it is defined, and each domain is a premise named in
  the verdict (``domain of log(x)``), as a hypothesis would be.
* :data:`POLYCARPOU_IOANNOU` is ``kappa = 0.2785``: the least upper bound of ``|a| - a tanh(a)`` is
  ``W(1/e) = 0.278464542761...`` (Lambert's W; at the maximiser ``a* = (1 + W(1/e))/2`` it equals
  ``W(1/e)``), and ``0.2785`` rounds it up.
  :func:`dzsym.prove.enclosure.polycarpou_ioannou_supremum` encloses ``W(1/e)`` in an arb ball;
  its test checks the ball lies below ``kappa``.
* Every fact is checked at many points with arb enclosures in ``tests/prove/test_smooth_facts.py``;
  a fact that failed there would be a false proof, so none is trusted untested.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import sympy as sp

__all__ = [
    "FACTS",
    "HALF_PI_ABOVE",
    "PAIR_FACTS",
    "POLYCARPOU_IOANNOU",
    "SMOOTH_FUNCTIONS",
    "Abstraction",
    "AppliedFact",
    "FunctionFact",
    "abstract",
    "is_smooth_application",
    "rewrite_tan",
    "smooth_applications",
]

#: The smooth functions the provers take, beside rational powers (``sqrt`` is ``Pow(a, 1/2)`` in sympy).
SMOOTH_FUNCTIONS = (sp.sin, sp.cos, sp.tan, sp.exp, sp.log, sp.tanh, sp.atan)

#: ``0.2785``, Polycarpou and Ioannou's constant, a proved upper bound of ``sup |a| - a tanh a = W(1/e)``.
POLYCARPOU_IOANNOU = sp.Rational(2785, 10000)
#: ``pi/2 = 1.5707963...`` rounded up: ``|atan a| < pi/2 < 1.5708``.
HALF_PI_ABOVE = sp.Rational(15708, 10000)


@dataclass(frozen=True)
class FunctionFact:
    """A fact about ``y = f(a)`` for every real ``a`` in ``f``'s domain.

    ``relation(a, y)`` builds it; ``source`` says why it holds (a textbook, or the one-line proof).
    """

    name: str
    function: str
    statement: str
    source: str
    relation: Callable


@dataclass(frozen=True)
class AppliedFact:
    """One fact introduced for one application in a claim: its name, the relation on the abstraction
    variables, the application it is about and the table entry it came from."""

    name: str
    relation: sp.Basic
    application: sp.Expr
    statement: str
    source: str


def _odd_taylor(cubic):
    """``a^2 - c a^4 <= a y <= a^2``: for ``a >= 0``, ``a - c a^3 <= y <= a``, and the odd mirror."""
    return lambda a, y: sp.And(a * y <= a**2, a * y >= a**2 - cubic * a**4)


def _sign_of_argument(a, y):
    return a * y >= 0


def _below_argument(a, y):
    return sp.Abs(y) <= sp.Abs(a)


#: The facts of each function: ``{name: (FunctionFact, ...)}``; tan is rewritten (module notes).
FACTS = {
    "sin": (
        FunctionFact("sin range", "sin", "-1 <= sin a <= 1", "range of sin",
                     lambda a, y: sp.And(y >= -1, y <= 1)),
        FunctionFact("sin below its argument", "sin", "|sin a| <= |a|",
                     "mean value theorem, |cos| <= 1", _below_argument),
        FunctionFact("sin Taylor bounds", "sin", "a^2 - a^4/6 <= a sin a <= a^2",
                     "a - a^3/6 <= sin a <= a for a >= 0 (Taylor with remainder; sin odd); gives x sin x <= x^2",
                     _odd_taylor(sp.Rational(1, 6))),
    ),
    "cos": (
        FunctionFact("cos range", "cos", "-1 <= cos a <= 1", "range of cos", lambda a, y: sp.And(y >= -1, y <= 1)),
        FunctionFact("cos Taylor bounds", "cos", "1 - a^2/2 <= cos a <= 1 - a^2/2 + a^4/24",
                     "Taylor with remainder, for every real a (the remainders' signs alternate)",
                     lambda a, y: sp.And(y >= 1 - a**2 / 2, y <= 1 - a**2 / 2 + a**4 / 24)),
    ),
    "exp": (
        FunctionFact("exp positive", "exp", "exp a > 0", "range of exp", lambda a, y: y > 0),
        FunctionFact("exp above its tangent", "exp", "exp a >= 1 + a", "convexity of exp", lambda a, y: y >= 1 + a),
        FunctionFact("exp cubic lower bound", "exp", "exp a >= 1 + a + a^2/2 + a^3/6",
                     "Taylor with remainder exp(xi) a^4/24 >= 0, every real a",
                     lambda a, y: y >= 1 + a + a**2 / 2 + a**3 / 6),
        FunctionFact("exp sign", "exp", "a (exp a - 1) >= 0", "exp increasing, exp 0 = 1",
                     lambda a, y: a * (y - 1) >= 0),
        FunctionFact("exp upper bound", "exp", "a < 1 implies exp a (1 - a) <= 1",
                     "exp(-a) >= 1 - a (convexity)", lambda a, y: sp.Or(a >= 1, y * (1 - a) <= 1)),
    ),
    "log": (
        FunctionFact("domain of log", "log", "a > 0", "log is defined for a > 0 only", lambda a, y: a > 0),
        FunctionFact("log below its tangent", "log", "log a <= a - 1", "concavity of log", lambda a, y: y <= a - 1),
        FunctionFact("log lower bound", "log", "a log a >= a - 1", "log a >= 1 - 1/a (log(1/a) <= 1/a - 1), a > 0",
                     lambda a, y: a * y >= a - 1),
        FunctionFact("log sign", "log", "(a - 1) log a >= 0", "log increasing, log 1 = 0",
                     lambda a, y: (a - 1) * y >= 0),
    ),
    "tanh": (
        FunctionFact("tanh range", "tanh", "-1 < tanh a < 1", "range of tanh", lambda a, y: sp.And(y > -1, y < 1)),
        FunctionFact("tanh sign", "tanh", "a tanh a >= 0", "tanh odd and increasing", _sign_of_argument),
        FunctionFact("tanh below its argument", "tanh", "|tanh a| <= |a|", "mean value theorem, sech^2 <= 1",
                     _below_argument),
        FunctionFact("tanh Taylor bounds", "tanh", "a^2 - a^4/3 <= a tanh a <= a^2",
                     "a - a^3/3 <= tanh a <= a for a >= 0: (tanh a - a + a^3/3)' = a^2 - tanh^2 a >= 0; tanh odd",
                     _odd_taylor(sp.Rational(1, 3))),
        FunctionFact("Polycarpou-Ioannou", "tanh", "|a| - a tanh a <= 0.2785",
                     "Polycarpou & Ioannou 1996, lemma 1: sup |a| - a tanh a = W(1/e) = 0.27846..., rounded up",
                     lambda a, y: sp.Abs(a) - a * y <= POLYCARPOU_IOANNOU),
    ),
    "atan": (
        FunctionFact("atan range", "atan", "|atan a| < 1.5708", "range of atan is (-pi/2, pi/2), pi/2 < 1.5708",
                     lambda a, y: sp.And(y > -HALF_PI_ABOVE, y < HALF_PI_ABOVE)),
        FunctionFact("atan sign", "atan", "a atan a >= 0", "atan odd and increasing", _sign_of_argument),
        FunctionFact("atan below its argument", "atan", "|atan a| <= |a|", "mean value theorem, atan' <= 1",
                     _below_argument),
        FunctionFact("atan Taylor bounds", "atan", "a^2 - a^4/3 <= a atan a <= a^2",
                     "a - a^3/3 <= atan a <= a for a >= 0: (atan a - a + a^3/3)' = a^4/(1 + a^2) >= 0; atan odd",
                     _odd_taylor(sp.Rational(1, 3))),
    ),
}

#: Facts about two functions of one argument: ``(first, second, FunctionFact)``, relation ``(a, y1, y2)``.
PAIR_FACTS = (
    ("sin", "cos", FunctionFact("Pythagoras", "sin, cos", "sin^2 a + cos^2 a = 1", "the unit circle",
                                lambda a, s, c: sp.Eq(s**2 + c**2, 1))),
)


def _power_facts(base, exponent, y) -> list:
    """``y = base**(p/q)`` (principal root, real for ``base >= 0``): its domain, sign and algebraic relation."""
    p, q = int(exponent.p), int(exponent.q)
    name = "sqrt" if exponent == sp.S.Half else f"power {exponent}"
    domain = base > 0 if p < 0 else base >= 0
    algebraic = sp.Eq(y**q, base**p) if p > 0 else sp.Eq(y**q * base**(-p), 1)
    return [
        (f"domain of {name}", domain, f"a {'>' if p < 0 else '>='} 0",
         f"a**({exponent}) is real only for a {'>' if p < 0 else '>='} 0"),
        (f"{name} nonnegative", y > 0 if p < 0 else y >= 0, f"a**({exponent}) >= 0", "the principal root"),
        (f"{name} algebraic", algebraic, f"(a**({exponent}))**{q} = a**{p}", "definition of the root"),
    ]


def is_smooth_application(node) -> bool:
    """A node the abstraction replaces: a smooth function of the table or a non-integer rational power."""
    if isinstance(node, SMOOTH_FUNCTIONS):
        return True
    return isinstance(node, sp.Pow) and node.exp.is_Rational and not node.exp.is_Integer


def smooth_applications(*exprs) -> set:
    """Every application of a smooth function (or rational power) in ``exprs``."""
    found = set()
    for expr in exprs:
        for node in sp.preorder_traversal(sp.sympify(expr)):
            if is_smooth_application(node):
                found.add(node)
    return found


def rewrite_tan(expr):
    """``expr`` with ``tan(a)`` written ``sin(a)/cos(a)`` (module notes)."""
    expr = sp.sympify(expr)
    if not expr.has(sp.tan):
        return expr
    return expr.replace(lambda n: isinstance(n, sp.tan), lambda n: sp.sin(n.args[0]) / sp.cos(n.args[0]))


def _positive_denominator_form(relation):
    """An inequality ``l < r`` as ``num < 0`` where ``l - r = num/den`` with ``den`` provably positive
    (the same set: the solvers then need not multiply through, as for ``tanh(s/eps)``)."""
    if not isinstance(relation, (sp.StrictLessThan, sp.LessThan, sp.StrictGreaterThan, sp.GreaterThan)):
        return relation
    difference = relation.lhs - relation.rhs
    numerator, denominator = sp.fraction(sp.together(difference))
    if denominator == 1 or not denominator.is_positive:
        return relation
    return type(relation)(sp.expand(numerator), 0)


def _scaled(relation):
    """Each conjunct in :func:`_positive_denominator_form` (the relation itself when nothing changes)."""
    if isinstance(relation, sp.And):
        return sp.And(*[_scaled(arg) for arg in relation.args])
    return _positive_denominator_form(relation)


@dataclass(frozen=True)
class Abstraction:
    """Expressions with every smooth application replaced by a variable, and the facts about the variables.

    ``variables`` maps each fresh variable to the application it stands for (in terms of earlier
    variables for nested ones); :meth:`restore` undoes the replacement.
    """

    expressions: tuple
    variables: dict
    facts: tuple

    def restore(self, expr):
        """``expr`` with the abstraction variables replaced by the applications again."""
        expr = sp.sympify(expr)
        for variable, application in reversed(list(self.variables.items())):
            expr = expr.xreplace({variable: application})
        return expr

    @property
    def applications(self) -> tuple:
        return tuple(self.restore(v) for v in self.variables)


def _variable_name(application, taken) -> str:
    name = f"{application}".replace(" ", "")
    name = f"[{name}]"
    while name in taken:
        name += "'"
    return name


def abstract(*exprs, facts_table=None, pair_facts=None) -> Abstraction:
    """Replace every smooth application in ``exprs`` by a fresh real variable, innermost first, and
    collect the facts of :data:`FACTS` (or ``facts_table``: a test injects a wrong one) for each.

    The variables are real symbols named after the application (``[sin(x1)]``), distinct from every
    symbol of ``exprs``.
    """
    table = FACTS if facts_table is None else facts_table
    pairs = PAIR_FACTS if pair_facts is None else pair_facts
    exprs = [rewrite_tan(e) for e in exprs]
    taken = {str(s) for e in exprs for s in sp.sympify(e).free_symbols}
    variables: dict = {}
    by_application: dict = {}
    facts: list = []

    def replace_innermost(expr):
        while True:
            candidates = [n for n in sp.preorder_traversal(expr) if is_smooth_application(n)
                          and not any(is_smooth_application(m) for m in sp.preorder_traversal(n) if m is not n)]
            if not candidates:
                return expr
            mapping = {}
            for node in candidates:
                if node not in by_application:
                    name = _variable_name(_restore(node), taken)
                    taken.add(name)
                    variable = sp.Symbol(name, real=True)
                    by_application[node] = variable
                    variables[variable] = node
                    facts.extend(_facts_for(node, variable, table))
                mapping[node] = by_application[node]
            expr = expr.xreplace(mapping)

    def _restore(node):
        for variable, application in reversed(list(variables.items())):
            node = node.xreplace({variable: application})
        return node

    results = tuple(replace_innermost(sp.sympify(e)) for e in exprs)
    by_function: dict = {}
    for node, variable in by_application.items():
        if isinstance(node, sp.Function):
            by_function.setdefault((node.func.__name__, node.args[0]), (node, variable))
    for first, second, fact in pairs:
        for (name, argument), (node, variable) in list(by_function.items()):
            other = by_function.get((second, argument))
            if name == first and other is not None:
                facts.append(AppliedFact(f"{fact.name} at {_restore(argument)}",
                                         fact.relation(argument, variable, other[1]), _restore(node),
                                         fact.statement, fact.source))
    kept = []
    for fact in facts:  # a fact about a number (sqrt(2) >= 0) may evaluate to True: nothing to add
        if fact.relation == sp.false:
            raise ValueError(f"the fact {fact.name!r} is false: {fact.statement}")
        if fact.relation != sp.true:
            kept.append(fact)
    return Abstraction(results, variables, tuple(kept))


def _facts_for(node, variable, table) -> list:
    if isinstance(node, sp.Pow):
        base, exponent = node.args
        out = []
        for name, relation, statement, source in _power_facts(base, exponent, variable):
            out.append(AppliedFact(f"{name} of {node}", _scaled(relation), node, statement, source))
        return out
    name = node.func.__name__
    (argument,) = node.args
    where = str(node)
    return [AppliedFact(f"{fact.name} at {where}", _scaled(fact.relation(argument, variable)), node,
                        fact.statement, fact.source) for fact in table.get(name, ())]

