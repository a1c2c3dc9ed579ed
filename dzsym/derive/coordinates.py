"""Changes of variables for proofs: an invertible map from the coordinates a claim is written in to
the coordinates it is decided in, and the raw error coordinates of a filtered-error derivation.

Notes
-----
A claim is ``for all x with H(x): R(x) <= 0``. Some of its real variables ``x_E`` (the *replaced*
ones) are traded for new coordinates ``y = A x_E + b``, where ``A`` and ``b`` may depend on the other
variables (kept as they are) and on parameters, but not on ``x_E``. For every value of the others
the map ``x_E -> y`` is affine with Jacobian determinant ``det A``; where ``det A`` is provably
nonzero (sympy's sign reasoning on the symbols' assumptions) it is a bijection of ``R^k``, so::

    for all x with H(x): R(x) <= 0    <=>    for all y with H(x(y)): R(x(y)) <= 0,
    x_E(y) = A^-1 (y - b).

Both sides range over every real value: a replaced variable and a new coordinate carry no sign
assumption (the image of ``R^k`` is ``R^k``), and neither may be an integer. A point found in the
new coordinates is mapped back with :meth:`ChangeOfVariables.to_original` and must be re-evaluated
on the original claim before it counts as a counterexample.

The filtered error of both papers, ``s = Lambda^T x_tilde`` (``Lambda`` the coefficients of
``(p + lambda)^(n-1)``, :func:`~dzsym.model.filtered_error.lambda_vector`), is the motivating case: a
derivation stated in ``(x_tilde_1, ..., x_tilde_n)`` has ``x_tilde`` only through ``s``, and the
change ``y = Lambda^T x_tilde`` (replacing ``x_tilde_n``, whose coefficient is 1) gives back the
derivation in ``s``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from fractions import Fraction

import sympy as sp

from dzsym.errors import DerivationError
from dzsym.model.filtered_error import lambda_vector
from dzsym.model.semantics import sign_assumptions

__all__ = ["ChangeOfVariables", "change_of_variables", "free_real", "representative_value",
           "in_error_coordinates"]


def free_real(symbol) -> bool:
    """A real symbol with no sign assumption and not an integer: it may take any real value."""
    return isinstance(symbol, sp.Symbol) and bool(symbol.is_real) and not sign_assumptions(symbol)


def representative_value(symbol) -> Fraction:
    """A value allowed by ``symbol``'s sign assumptions (for a variable a point leaves free)."""
    facts = set(sign_assumptions(symbol))
    if "negative" in facts or ("nonpositive" in facts and "nonzero" in facts):
        return Fraction(-1)
    if facts & {"positive", "nonzero"}:
        return Fraction(1)
    return Fraction(0)


@dataclass(frozen=True)
class ChangeOfVariables:
    """An invertible affine change ``y = A x_E + b`` of some of a claim's variables.

    Build it with :func:`change_of_variables`, which checks it.

    Attributes
    ----------
    definitions : tuple of (Symbol, Expr)
        Each new coordinate and its value in the original variables.
    replaced : tuple of Symbol
        The original variables the new coordinates replace, in the order of ``definitions``.
    inverse : dict
        ``{replaced variable: its value in the new coordinates and the kept variables}``.
    determinant : Expr
        ``det A``, the Jacobian determinant of the map, provably nonzero.
    origin : str
        Where the change comes from (``"declared"`` by the derivation, ``"found"`` by the prover).
    """

    definitions: tuple
    replaced: tuple
    inverse: dict
    determinant: sp.Expr
    origin: str = "declared"

    @property
    def new(self) -> tuple:
        return tuple(symbol for symbol, _ in self.definitions)

    def apply(self, expr):
        """``expr`` in the new coordinates (expanded, so that the combinations collapse)."""
        return sp.expand(sp.sympify(expr).xreplace(self.inverse))

    def apply_relation(self, relation):
        """A hypothesis (a relation or a boolean combination) in the new coordinates, each side expanded."""
        return sp.sympify(relation).xreplace(self.inverse).replace(
            lambda node: isinstance(node, sp.core.relational.Relational), _expanded_sides)

    def to_original(self, point: dict, symbols=()) -> dict:
        """``point`` (values of the new coordinates and kept variables) in the original variables.

        A variable of ``symbols`` or of the inverse map that ``point`` leaves free (the claim in
        the new coordinates no longer depends on it) takes :func:`representative_value`; the new
        coordinates are dropped. Values are exact (``Fraction``).
        """
        point = {s: _fraction(v) for s, v in point.items()}
        needed = set(symbols).union(*(e.free_symbols for e in self.inverse.values()))
        for symbol in sorted(needed - set(point) - set(self.new), key=str):
            point[symbol] = representative_value(symbol)
        exact = {s: sp.Rational(v.numerator, v.denominator) for s, v in point.items()}
        original = {s: v for s, v in point.items() if s not in set(self.new)}
        for variable, value in self.inverse.items():
            number = value.xreplace(exact)  # rational wherever the assumptions hold (det A is nonzero there)
            if number.is_Rational:  # else left out: an incomplete point is never confirmed
                original[variable] = Fraction(int(number.p), int(number.q))
        return original

    def describe(self) -> str:
        """One line for a verdict: the new coordinates, what they replace and the determinant."""
        parts = [f"{new} = {value}" for new, value in self.definitions]
        replaced = ", ".join(map(str, self.replaced))
        return f"{'; '.join(parts)} (replacing {replaced}; Jacobian determinant {self.determinant}; {self.origin})"


def _expanded_sides(relation):
    """``relation`` with both sides expanded (so that a combination collapses), unless that decides it."""
    expanded = relation.func(sp.expand(relation.lhs), sp.expand(relation.rhs))
    return relation if isinstance(expanded, sp.logic.boolalg.BooleanAtom) else expanded


def _fraction(value) -> Fraction:
    if isinstance(value, Fraction):
        return value
    rational = sp.Rational(value)
    return Fraction(int(rational.p), int(rational.q))


def change_of_variables(definitions, variables, *, prefer=(), field="coordinates",
                        origin="declared") -> ChangeOfVariables:
    """Check and build the change of variables ``{new symbol: expression in the old variables}``.

    Parameters
    ----------
    definitions : dict
        Each new coordinate (a real symbol with no sign assumption, used nowhere else) and its value,
        affine in the variables it replaces.
    variables : sequence of Symbol
        The original variables, in declaration order. Each new coordinate replaces the last of them
        (among those its definition uses and no earlier coordinate replaced) that keeps the
        Jacobian determinant provably nonzero.
    prefer : sequence of Symbol, optional
        The variable each new coordinate should replace, in the order of ``definitions``, tried first.
    field : str
        The field named in an error message.

    Raises
    ------
    DerivationError
        One line naming ``field`` and the value: a coordinate that is not a fresh free real symbol,
        a definition not affine in the variables it may replace, or a map whose Jacobian
        determinant is not provably nonzero (not invertible).
    """
    definitions = dict(definitions)
    shown = "{" + ", ".join(f"{k}: {v}" for k, v in definitions.items()) + "}"

    def fail(reason):
        raise DerivationError(f"{field}={shown}: {reason}")

    if not definitions:
        fail("give at least one new coordinate and its value in the old ones")
    variables = tuple(variables)
    names = {s.name for s in variables}
    for new, value in definitions.items():
        if not free_real(new):
            fail(f"the new coordinate {new!r} must be a sympy Symbol declared real with no sign assumption "
                 "(a linear image of R is all of R)")
        if new.name in names or any(new.name == s.name for s in sp.sympify(value).free_symbols):
            fail(f"the new coordinate {new} must have a name of its own, not one of the old variables'")
    candidates = [v for v in variables if free_real(v)]
    replaced: list = []
    rows = []
    for new, value in definitions.items():
        value = sp.sympify(value)
        usable = [v for v in reversed(candidates) if v in value.free_symbols and v not in replaced]
        wanted = prefer[len(replaced)] if len(replaced) < len(prefer) else None
        if wanted in usable:
            usable.remove(wanted)
            usable.insert(0, wanted)
        if not usable:
            fail(f"the value of {new} uses no real variable without sign assumptions to replace")
        chosen = None
        for variable in usable:
            trial = replaced + [variable]
            matrix = _coefficients([definitions[n] for n in list(definitions)[:len(trial)]], trial)
            if matrix is not None and _nonzero(matrix.det()):
                chosen = variable
                break
        if chosen is None:
            fail(f"no variable of {new} = {value} can be replaced invertibly (the Jacobian determinant is not "
                 "provably nonzero, or the value is not affine in the variables it may replace)")
        replaced.append(chosen)
        rows.append(value)
    matrix = _coefficients(rows, replaced)
    if matrix is None:
        fail("the values are not affine in the variables they replace")
    determinant = sp.factor(matrix.det())
    if not _nonzero(determinant):
        fail(f"the map is not invertible: its Jacobian determinant {determinant} is not provably nonzero")
    offset = sp.Matrix(rows) - matrix * sp.Matrix(replaced)
    solution = matrix.LUsolve(sp.Matrix(list(definitions)) - offset)
    inverse = {variable: sp.expand(sp.simplify(solution[i])) for i, variable in enumerate(replaced)}
    return ChangeOfVariables(definitions=tuple(definitions.items()), replaced=tuple(replaced), inverse=inverse,
                             determinant=determinant, origin=origin)


def _coefficients(rows, variables):
    """``A`` with ``rows = A variables + b`` and neither ``A`` nor ``b`` depending on ``variables``; else None."""
    try:
        matrix, _ = sp.linear_eq_to_matrix([sp.expand(r) for r in rows], list(variables))
    except (sp.PolynomialError, ValueError):
        return None
    if matrix.free_symbols & set(variables):
        return None
    return matrix


def _nonzero(value) -> bool:
    return bool(sp.sympify(value).is_nonzero)


def in_error_coordinates(derivation, s, x_tilde, lam, *, name=None):
    """``derivation`` stated in the raw error coordinates ``x_tilde`` instead of the filtered error ``s``.

    The state ``s`` is replaced by ``x_tilde_1, ..., x_tilde_n`` with ``s := Lambda^T x_tilde``
    everywhere (rates, ``V``, hypotheses, claims) and the rates of the error chain,
    ``x_tilde_i' = x_tilde_(i+1)`` (i < n) and ``x_tilde_n' = s' - sum_(i<n) Lambda_i x_tilde_(i+1)``,
    as a user who writes an n-th order plant in its error coordinates states it. ``lam`` (the filter
    pole, positive) is declared a design parameter if it is not already declared.

    Parameters
    ----------
    derivation : Derivation
        A derivation with ``s`` among its states.
    s : Symbol
        The filtered-error state.
    x_tilde : sequence of Symbol
        The error coordinates, fresh real symbols, ``n = len(x_tilde) >= 2``.
    lam : Symbol
        The filter pole ``lambda``.
    """
    x_tilde = tuple(x_tilde)
    if s not in derivation.dynamics:
        raise DerivationError(f"s={s!r} is not a state of derivation {derivation.name!r}; "
                              f"its states are {list(derivation.states)}")
    if len(x_tilde) < 2:
        raise DerivationError(f"x_tilde={x_tilde!r} needs at least two error coordinates (n >= 2)")
    taken = {symbol.name for symbol in derivation.declared}
    for coordinate in x_tilde:
        if not isinstance(coordinate, sp.Symbol) or not coordinate.is_real or coordinate.name in taken:
            raise DerivationError(f"x_tilde={x_tilde!r}: {coordinate!r} must be a fresh real Symbol, "
                                  "not one the derivation already declares")
    weights = lambda_vector(len(x_tilde), lam)
    to_raw = {s: sum(w * x for w, x in zip(weights, x_tilde))}

    def raw(expr):
        return sp.sympify(expr).xreplace(to_raw)

    chain = {x_tilde[i]: x_tilde[i + 1] for i in range(len(x_tilde) - 1)}
    chain[x_tilde[-1]] = raw(derivation.dynamics[s]) - sum(w * x for w, x in zip(weights[:-1], x_tilde[1:]))
    dynamics = {}
    for state, rate in derivation.dynamics.items():
        if state == s:
            dynamics.update(chain)
        else:
            dynamics[state] = raw(rate)
    hypotheses = tuple(replace(h, relation=raw(h.relation)) for h in derivation.hypotheses)
    claims = tuple(replace(c, bound=raw(c.bound), lhs=None if c.lhs is None else raw(c.lhs),
                           extra=tuple(replace(h, relation=raw(h.relation)) for h in c.extra))
                   for c in derivation.claims)
    design = derivation.design if lam in derivation.declared else (*derivation.design, lam)
    return replace(derivation, name=name or f"{derivation.name}-raw-{len(x_tilde)}", dynamics=dynamics,
                   lyapunov=raw(derivation.lyapunov), signals=tuple(x for x in derivation.signals if x != s),
                   design=design, hypotheses=hypotheses, claims=claims)
