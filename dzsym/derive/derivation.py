"""The declaration of a Lyapunov derivation and the chain rule along its closed loop.

A :class:`Derivation` is pointwise: the states are the error coordinates the Lyapunov candidate
depends on (``s``, estimates, observer errors), their rates are the closed-loop dynamics with the
laws substituted, and the values of unknown functions at the current point (``Y_i(x, t)``,
``u_fd``, ``d(v)``, ``G(x)`` ...) are *signals*: free real symbols constrained only by the
hypotheses. A claim ``V' <= W`` is then an inequality over all states, signals and parameters that
satisfy the hypotheses.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace

import sympy as sp
from mpmath import libmp

from dzsym.derive.coordinates import ChangeOfVariables, change_of_variables
from dzsym.derive.notebook import derivation_latex
from dzsym.errors import DerivationError, DerivationWarning
from dzsym.model.filtered_error import sat
from dzsym.model.semantics import sign_assumptions, unsupported_assumptions
from dzsym.model.smooth import SMOOTH_FUNCTIONS

__all__ = ["Assumption", "Claim", "Derivation", "SUPPORTED_FUNCTIONS", "PROVED", "REFUTED", "UNKNOWN", "VACUOUS",
           "ERROR", "exact", "exact_float", "describe_symbol"]

PROVED, REFUTED, UNKNOWN = "proved", "refuted", "unknown"
#: The hypotheses and sign assumptions of a claim contradict each other: it holds vacuously.
VACUOUS = "vacuous"
#: The provers failed on the claim (an internal error, an expression they cannot translate).
ERROR = "error"


def exact_float(value) -> sp.Rational:
    """The exact rational a float stands for, as written.

    A sympy ``Float`` of more than double precision (``sp.Float("0.10000000000000000001", 30)``)
    is read as the decimal of its own precision (``1/10 + 1/10**20``), never rounded to a double
    first; a double (a Python ``float``, or a ``Float`` of 53 bits) as the shortest decimal that
    rounds back to it (``0.1`` is ``1/10``, ``0.1 + 0.2`` is ``3/10 + 4/10**17``). A decimal that
    does not round back to the ``Float`` (which cannot happen for one written in decimal) falls
    back to its exact binary value.
    """
    value = sp.Float(value) if not isinstance(value, sp.Float) else value
    if value._prec <= 53:
        return sp.Rational(repr(float(value)))
    decimal = libmp.to_str(value._mpf_, libmp.prec_to_dps(value._prec))
    candidate = sp.Rational(decimal)
    if sp.Float(candidate, precision=value._prec)._mpf_ == value._mpf_:
        return candidate
    return sp.Rational(*libmp.to_rational(value._mpf_))


def exact(expr):
    """``expr`` with every float replaced by the exact rational it stands for (:func:`exact_float`).

    Provers decide exact statements: ``0.1 * 1.05`` in binary is not ``0.105``, and a claim that
    holds with equality on a boundary would be refuted by rounding alone.
    """
    expr = sp.sympify(expr)
    if not isinstance(expr, sp.Basic):
        return expr
    floats = expr.atoms(sp.Float)
    return expr.xreplace({f: exact_float(f) for f in floats}) if floats else expr


def describe_symbol(symbol) -> str:
    """``"d (positive)"``: a symbol's name with its sign assumptions, to tell apart two with one name."""
    facts = sign_assumptions(symbol) or (("real",) if symbol.is_real else ("no assumptions",))
    return f"{symbol} ({', '.join(facts)})"


#: The expression nodes a derivation may use; the provers translate each of them (the smooth ones with
#: their facts, :mod:`dzsym.model.smooth`; rational powers such as ``sqrt`` are supported too).
SUPPORTED_FUNCTIONS = (sp.Abs, sp.sign, sat, sp.Piecewise, sp.Min, sp.Max, sp.Heaviside, *SMOOTH_FUNCTIONS)
_BOOLEAN = (sp.core.relational.Relational, sp.logic.boolalg.BooleanFunction)


@dataclass(frozen=True)
class Assumption:
    """A named fact: an inequality or a boolean combination of inequalities."""

    name: str
    relation: sp.Basic
    statement: str = ""

    def __post_init__(self):
        _text("hypothesis name", self.name, empty=False)
        relation = self.relation
        if isinstance(relation, sp.Basic) and not isinstance(relation, bool):
            relation = exact(relation)
            object.__setattr__(self, "relation", relation)
        if isinstance(relation, bool) or relation in (sp.true, sp.false):
            raise DerivationError(
                f"hypothesis {self.name!r} is the constant {relation!r}, not a relation: "
                "it was probably evaluated before it reached dzsym (write it with sympy symbols)"
            )
        if not isinstance(relation, _BOOLEAN):
            raise DerivationError(
                f"hypothesis {self.name!r} = {relation!r} is not a relation; write it as, e.g., "
                "sp.Abs(d) <= rho"
            )
        _require_finite(f"hypothesis {self.name!r}", relation)


def _expression(where: str, value) -> sp.Expr:
    """``value`` as a sympy expression, or one clear error: a relation, None or text is not a bound."""
    if value is None or isinstance(value, (bool, str, bytes)):
        raise DerivationError(f"{where} is {value!r}: write the right-hand side W of V' <= W as a sympy "
                              "expression, e.g. -k_d * s**2")
    try:
        expr = sp.sympify(value, strict=True)
    except (sp.SympifyError, TypeError):
        raise DerivationError(f"{where} = {value!r} is not a sympy expression") from None
    if isinstance(expr, _BOOLEAN) or expr in (sp.true, sp.false):
        raise DerivationError(f"{where} = {expr} is a relation; give the bound W alone (the claim is V' <= W)")
    if not isinstance(expr, sp.Expr) or getattr(expr, "is_Matrix", False):
        raise DerivationError(f"{where} = {expr!r} is a {type(expr).__name__}, not a scalar expression")
    _require_finite(where, expr)
    return expr


#: Values no inequality can be decided on: a prover would read ``nan <= 0`` or ``zoo`` as a finding.
_NOT_FINITE = (sp.nan, sp.zoo, sp.oo, -sp.oo)


def _require_finite(where: str, expr) -> None:
    """One clear error when ``expr`` holds ``nan``, ``zoo`` (1/0) or an infinity: malformed, not a finding."""
    if isinstance(expr, sp.Basic) and any(expr.has(bad) for bad in _NOT_FINITE):
        raise DerivationError(f"{where} = {expr} holds nan, zoo (a division by zero) or an infinity: "
                              "write it with finite numbers")


def _text(where: str, value, *, empty: bool = True) -> str:
    if not isinstance(value, str) or (not empty and not value.strip()):
        raise DerivationError(f"{where}={value!r} must be a {'' if empty else 'non-empty '}string")
    return value


def _sequence(where: str, value, kind, what: str) -> tuple:
    """``value`` as a tuple of ``kind`` items, or one error naming the field (a string is not a sequence)."""
    if value is None or isinstance(value, (str, bytes, dict)) or not hasattr(value, "__iter__"):
        raise DerivationError(f"{where}={value!r} must be a tuple of {what}")
    items = tuple(value)
    for item in items:
        if not isinstance(item, kind):
            hint = " (a Claim goes in claims=, an Assumption in hypotheses=)" if isinstance(item, (Claim, Assumption)) \
                else ""
            raise DerivationError(f"{where} holds {item!r}, a {type(item).__name__}, not {what}{hint}")
    return items


@dataclass(frozen=True)
class Claim:
    """A claimed bound ``V' <= bound`` (or ``lhs <= bound`` when ``lhs`` is given).

    Parameters
    ----------
    id : str
        THEORY.md's id (W1, S1, T1, T2) or one of the project's own.
    bound : Expr
        The right-hand side ``W``.
    statement : str
        The claim in words, with its source.
    expect : str
        ``"proved"`` for a claim the paper makes and we expect to hold, ``"refuted"`` for a
        finding or a mutant that must be refuted with a confirmed counterexample.
    without : tuple of str
        Names of the derivation's hypotheses this claim does not assume.
    extra : tuple of Assumption
        Hypotheses only this claim assumes.
    lhs : Expr, optional
        A left-hand side other than ``V'`` (a step of a paper's chain of inequalities).
    follows : tuple of str
        The ids of the claims of the same derivation this one follows from (a chain: ``V' <= W1``
        and ``lhs=W1, W1 <= W2`` give ``V' <= W2``; a link may be proved under a hypothesis another
        link establishes). Such a claim is decided from its links (:mod:`dzsym.prove.chain`): each
        link proved, the links' inequalities implying the conclusion, each link's hypotheses
        discharged; it is not decided directly.
    """

    id: str
    bound: sp.Expr
    statement: str = ""
    expect: str = PROVED
    without: tuple = ()
    extra: tuple = ()
    lhs: sp.Expr | None = None
    follows: tuple = ()

    def __post_init__(self):
        if not isinstance(self.id, str) or not self.id.strip() or any(ord(c) < 32 for c in self.id):
            raise DerivationError(f"claim id={self.id!r} must be a non-empty string (THEORY.md's id, or your own)")
        if isinstance(self.follows, str) or not all(isinstance(x, str) for x in tuple(self.follows)):
            raise DerivationError(f"claim {self.id!r}: follows={self.follows!r} must be a tuple of claim ids")
        object.__setattr__(self, "follows", tuple(self.follows))
        if self.id in self.follows:
            raise DerivationError(f"claim {self.id!r} follows from itself")
        if self.expect not in (PROVED, REFUTED):
            raise DerivationError(f"claim {self.id!r}: expect={self.expect!r} must be 'proved' or 'refuted'")
        object.__setattr__(self, "without", _sequence(f"claim {self.id!r}: without", self.without, str,
                                                      "hypothesis names"))
        object.__setattr__(self, "extra", _sequence(f"claim {self.id!r}: extra", self.extra, Assumption,
                                                    "dzsym Assumptions"))
        object.__setattr__(self, "bound", exact(_expression(f"claim {self.id!r}: bound", self.bound)))
        if self.lhs is not None:
            object.__setattr__(self, "lhs", exact(_expression(f"claim {self.id!r}: lhs", self.lhs)))


@dataclass(frozen=True)
class Derivation:
    """A closed loop, a Lyapunov candidate and the claims about its derivative.

    Parameters
    ----------
    name, title, source : str
        Identification; ``source`` cites the paper's equations.
    dynamics : dict
        ``{state: rate}``, the closed-loop rates with the laws substituted (insertion order kept).
    lyapunov : Expr
        The candidate ``V`` (a function of the states and constants, not of time).
    signals : tuple of Symbol
        Pointwise values of functions of the trajectory (``Y_i``, ``u_fd``, ``d``, ...).
    unknowns : tuple of Symbol
        Unknown constants of the plant and the dead zone.
    design : tuple of Symbol
        Design parameters.
    hypotheses : tuple of Assumption
        The facts every claim may use (sign facts come from the symbols' assumptions too).
    claims : tuple of Claim
    coordinates : dict, optional
        Proof coordinates: ``{new symbol: its value in the declared variables}``, an invertible affine
        change the claims are decided in (:func:`~dzsym.derive.coordinates.change_of_variables`
        says which variable each replaces and checks the Jacobian determinant is provably nonzero).
        Counterexamples are still reported, and confirmed, in the declared variables.
    loop_candidate : bool, optional
        Whether ``lyapunov`` is the candidate the case's closed loop simulates (its ``V`` output).
        A case may hold several derivations, each with its own candidate (backstepping's ``V1``,
        ``V2 = V1 + z2^2/2``): the agreement check (:func:`dzsym.derive.case.check_agreement`)
        compares every derivation's rates with the loop's, and the candidate only of the one that
        says ``True``. Left ``None``, the candidate is compared unless another derivation of the case
        says ``True``; ``False`` never compares it.
    mass : (tuple of Symbol, Matrix), optional
        ``(states, M)``: the rates of ``states`` are ``M^{-1} f`` (a mechanical system's ``M(q) s' =
        f``, ``M`` symmetric). ``V'`` then reads those states' part of the chain rule as ``(M^{-1}
        dV/ds)^T (M s')``, each entry put over one denominator and cancelled (an exact identity), so
        ``V = s^T M s / 2`` gives ``s^T f`` without ``M^{-1}`` for the provers to untangle.
    """

    name: str
    title: str
    source: str
    dynamics: dict
    lyapunov: sp.Expr
    signals: tuple = ()
    unknowns: tuple = ()
    design: tuple = ()
    hypotheses: tuple = ()
    claims: tuple = ()
    coordinates: dict = field(default_factory=dict)
    loop_candidate: bool | None = None
    mass: tuple = ()

    def __post_init__(self):
        _text("derivation name", self.name, empty=False)
        for role in ("title", "source"):
            _text(f"derivation {self.name!r}: {role}", getattr(self, role))
        if not isinstance(self.dynamics, dict) or not self.dynamics:
            raise DerivationError(f"derivation {self.name!r}: dynamics={self.dynamics!r} must be a non-empty dict "
                                  "{state symbol: its closed-loop rate}")
        if self.lyapunov is None or isinstance(self.lyapunov, (bool, str, bytes)):
            raise DerivationError(f"derivation {self.name!r}: lyapunov={self.lyapunov!r} must be a sympy expression, "
                                  "the candidate V")
        for role, what in (("signals", "sympy Symbols"), ("unknowns", "sympy Symbols"), ("design", "sympy Symbols"),
                           ("hypotheses", "dzsym Assumptions"), ("claims", "dzsym Claims")):
            kind = {"hypotheses": Assumption, "claims": Claim}.get(role, sp.Symbol)
            object.__setattr__(self, role, _sequence(f"derivation {self.name!r}: {role}", getattr(self, role),
                                                     kind, what))
        if self.loop_candidate not in (None, True, False):
            raise DerivationError(f"derivation {self.name!r}: loop_candidate={self.loop_candidate!r} must be "
                                  "True, False or None")
        if isinstance(self.lyapunov, sp.MatrixBase | list | tuple) or (
                isinstance(self.lyapunov, sp.Basic) and not isinstance(self.lyapunov, sp.Expr)):
            raise DerivationError(
                f"derivation {self.name!r}: the Lyapunov candidate V={self.lyapunov!r} must be a scalar sympy "
                "expression, not a matrix or a relation; for a quadratic form write (e.T * P * e)[0, 0]"
            )
        try:
            dynamics = {k: exact(v) for k, v in self.dynamics.items()}
            lyapunov = exact(self.lyapunov)
        except (sp.SympifyError, TypeError, AttributeError) as error:
            raise DerivationError(f"derivation {self.name!r}: dynamics or lyapunov is not made of sympy "
                                  f"expressions: {error}") from None
        for state, rate in dynamics.items():
            _require_finite(f"derivation {self.name!r}: rate of {state}", rate)
        _require_finite(f"derivation {self.name!r}: the Lyapunov candidate", lyapunov)
        object.__setattr__(self, "dynamics", dynamics)
        object.__setattr__(self, "lyapunov", lyapunov)
        if not isinstance(self.coordinates, dict):
            raise DerivationError(f"derivation {self.name!r}: coordinates={self.coordinates!r} must be a dict "
                                  "{new symbol: its value in the declared variables}")
        object.__setattr__(self, "coordinates", {k: exact(v) for k, v in self.coordinates.items()})
        self._check_mass()
        self.validate()

    # -- declaration checks ------------------------------------------------------------------
    @property
    def states(self) -> tuple:
        return tuple(self.dynamics)

    @property
    def declared(self) -> set:
        return set(self.states) | set(self.signals) | set(self.unknowns) | set(self.design)

    def _check_symbols(self, where: str, expr) -> None:
        undeclared = sorted(describe_symbol(s) for s in sp.sympify(expr).free_symbols - self.declared)
        if undeclared:
            raise DerivationError(
                f"derivation {self.name!r}: {where} uses undeclared symbol(s) {', '.join(undeclared)}; "
                "declare each as a state, signal, unknown or design parameter"
            )

    def _check_functions(self, where: str, expr) -> None:
        for node in sp.preorder_traversal(sp.sympify(expr)):
            if isinstance(node, sp.Function) and not isinstance(node, SUPPORTED_FUNCTIONS):
                raise DerivationError(
                    f"derivation {self.name!r}: {where} uses the unsupported function {node.func.__name__}"
                    f" (in {node}); a pointwise derivation may use Abs, sign, sat, Piecewise, Min, Max, "
                    "Heaviside, sin, cos, tan, exp, log, tanh, atan and rational powers (sqrt): replace another "
                    "function by a signal symbol for its value"
                )

    def _parts(self) -> list:
        """Every expression of the derivation, with where it is, for the checks."""
        parts = [(f"rate of {state}", rate) for state, rate in self.dynamics.items()]
        parts.append(("the Lyapunov candidate", self.lyapunov))
        parts += [(f"hypothesis {h.name!r}", h.relation) for h in self.hypotheses]
        for claim in self.claims:
            parts.append((f"claim {claim.id!r}", claim.bound))
            if claim.lhs is not None:
                parts.append((f"claim {claim.id!r} left side", claim.lhs))
            parts += [(f"claim {claim.id!r} hypothesis {h.name!r}", h.relation) for h in claim.extra]
        return parts

    def _check_names(self, parts) -> None:
        """One name, one symbol: two symbols that differ only in their assumptions are a mistake."""
        seen: dict = {}
        places = [(role, s) for role in ("states", "signals", "unknowns", "design") for s in getattr(self, role)]
        places += [(where, s) for where, expr in parts for s in sp.sympify(expr).free_symbols]
        for where, symbol in places:
            if not isinstance(symbol, sp.Symbol):
                continue
            first = seen.setdefault(symbol.name, (where, symbol))
            if first[1] != symbol:
                raise DerivationError(
                    f"derivation {self.name!r} has two different symbols named {symbol.name!r}: "
                    f"{describe_symbol(first[1])} in {first[0]} and {describe_symbol(symbol)} in {where}; "
                    "sympy and the provers would treat them as unrelated. Create the symbol once and reuse it"
                )

    def _check_assumptions(self) -> None:
        for symbol in sorted(self.declared, key=str):
            unsupported = unsupported_assumptions(symbol)
            if unsupported:
                raise DerivationError(
                    f"derivation {self.name!r}: symbol {symbol.name!r} is declared {', '.join(unsupported)}, which "
                    "the provers do not honour; use only positive, nonnegative, negative, nonpositive, nonzero, "
                    "integer (or real) and state anything else as a hypothesis"
                )

    def _check_premises(self) -> None:
        in_v = self.lyapunov.free_symbols
        on_signals = sorted(str(s) for s in in_v & (set(self.signals) - set(self.states)))
        if on_signals:
            raise DerivationError(
                f"derivation {self.name!r}: the Lyapunov candidate depends on the signal {', '.join(on_signals)}, "
                "whose derivative the chain rule would take as zero; make it a state with a rate in dynamics, "
                "or remove it from V"
            )
        for state in self.states:
            if state not in in_v:
                warnings.warn(
                    f"derivation {self.name!r}: a rate for {state} is given but the Lyapunov candidate does not "
                    f"depend on {state}, so it plays no part in V'; remove it or check V",
                    DerivationWarning, stacklevel=4,
                )

    def validate(self) -> None:
        names = [s for s in self.states if not isinstance(s, sp.Symbol)]
        if names:
            raise DerivationError(f"derivation {self.name!r}: states must be Symbols, got {names}")
        parts = self._parts()
        self._check_names(parts)
        for claim in self.claims:
            unknown = set(claim.without) - {h.name for h in self.hypotheses}
            if unknown:
                raise DerivationError(f"claim {claim.id!r} drops unknown hypothesis {sorted(unknown)}")
        for where, expr in parts:
            self._check_symbols(where, expr)
            self._check_functions(where, expr)
        self._check_assumptions()
        self._check_premises()
        for value in self.coordinates.values():
            self._check_symbols("coordinates", value)
        self.change_of_coordinates()
        ids = [claim.id for claim in self.claims]
        if len(ids) != len(set(ids)):
            raise DerivationError(f"derivation {self.name!r} has duplicate claim ids {ids}")
        self._check_chains()

    def _check_chains(self) -> None:
        """Every cited claim exists, and no chain comes back to a claim it starts from."""
        cited = {claim.id: claim.follows for claim in self.claims}
        for claim in self.claims:
            missing = [link for link in claim.follows if link not in cited]
            if missing:
                raise DerivationError(f"derivation {self.name!r}: claim {claim.id!r} follows from {missing}, which "
                                      f"are not claims of it; it has {sorted(cited)}")

        def visit(node, path):
            if node in path:
                loop = " -> ".join((*path[path.index(node):], node))
                raise DerivationError(f"derivation {self.name!r}: the claims' chain is a cycle: {loop}")
            for link in cited[node]:
                visit(link, (*path, node))

        for claim in self.claims:
            visit(claim.id, ())

    def change_of_coordinates(self) -> ChangeOfVariables | None:
        """The declared proof coordinates, checked invertible; ``None`` when none are declared."""
        if not self.coordinates:
            return None
        variables = (*self.states, *self.signals, *self.unknowns, *self.design)
        return change_of_variables(self.coordinates, variables, field=f"derivation {self.name!r}: coordinates")

    # -- the chain rule --------------------------------------------------------------------
    def _repr_latex_(self) -> str:
        return derivation_latex(self)

    def _check_mass(self) -> None:
        if not self.mass:
            return
        try:
            block, matrix = self.mass
            block, matrix = tuple(block), sp.Matrix(matrix)
        except (TypeError, ValueError, sp.SympifyError):
            raise DerivationError(f"derivation {self.name!r}: mass={self.mass!r} must be (states, M)") from None
        if matrix.shape != (len(block), len(block)) or any(s not in self.dynamics for s in block):
            raise DerivationError(f"derivation {self.name!r}: mass names states {block} (each with a rate) and an "
                                  f"{len(block)} x {len(block)} matrix, not {matrix.shape}")
        if (matrix - matrix.T).applyfunc(sp.expand) != sp.zeros(len(block)):
            raise DerivationError(f"derivation {self.name!r}: the mass matrix {matrix} is not symmetric")
        self._check_symbols("the mass matrix", sp.Add(*matrix))
        object.__setattr__(self, "mass", (block, matrix.applyfunc(exact)))

    def lyapunov_rate(self) -> sp.Expr:
        """``V' = sum_i dV/dx_i x_i'`` along the closed loop (through ``M`` for a ``mass`` block)."""
        if not self.mass:
            return sum(sp.diff(self.lyapunov, state) * rate for state, rate in self.dynamics.items())
        block, matrix = self.mass
        rest = sum(sp.diff(self.lyapunov, state) * rate for state, rate in self.dynamics.items() if state not in block)
        gradient = sp.Matrix([sp.diff(self.lyapunov, state) for state in block])
        weights = matrix.LUsolve(gradient).applyfunc(sp.cancel)  # M^{-1} dV/ds (M symmetric)
        forces = (matrix * sp.Matrix([self.dynamics[state] for state in block])).applyfunc(sp.cancel)  # M s'
        return rest + sum(w * f for w, f in zip(weights, forces))

    def claim(self, claim_id: str) -> Claim:
        for claim in self.claims:
            if claim.id == claim_id:
                return claim
        raise DerivationError(
            f"derivation {self.name!r} has no claim {claim_id!r}; it has {[c.id for c in self.claims]}"
        )

    def hypotheses_for(self, claim: Claim) -> tuple:
        kept = tuple(h for h in self.hypotheses if h.name not in set(claim.without))
        return kept + tuple(claim.extra)

    def lhs(self, claim: Claim) -> sp.Expr:
        return self.lyapunov_rate() if claim.lhs is None else claim.lhs

    def residual(self, claim: Claim) -> sp.Expr:
        """``R = lhs - bound``: the claim holds where ``R <= 0``."""
        return self.lhs(claim) - claim.bound

    # -- variants (mutants, findings) -----------------------------------------------------------
    def with_rate(self, state, rate, *, name=None) -> Derivation:
        if state not in self.dynamics:
            raise DerivationError(f"derivation {self.name!r} has no state {state}")
        dynamics = dict(self.dynamics)
        dynamics[state] = rate
        return replace(self, dynamics=dynamics, name=name or self.name)

    def with_claims(self, *claims, name=None) -> Derivation:
        return replace(self, claims=tuple(claims), name=name or self.name)

    def with_hypotheses(self, *hypotheses, name=None) -> Derivation:
        return replace(self, hypotheses=tuple(hypotheses), name=name or self.name)

    def hypothesis(self, name: str) -> Assumption:
        for hypothesis in self.hypotheses:
            if hypothesis.name == name:
                return hypothesis
        raise DerivationError(f"derivation {self.name!r} has no hypothesis {name!r}")

    def substitute(self, values: dict, *, name=None) -> Derivation:
        """Fix some symbols (a design parameter, a bound) to values; they leave the declarations."""
        values = {sp.sympify(k): exact(v) for k, v in values.items()}

        def sub(expr):
            return sp.sympify(expr).subs(values)

        def drop(symbols):
            return tuple(s for s in symbols if s not in values)

        hypotheses = []
        for h in self.hypotheses:
            relation = sub(h.relation)
            if relation == sp.true:
                continue
            if relation == sp.false:
                raise DerivationError(f"substituting {values} makes hypothesis {h.name!r} false")
            hypotheses.append(replace(h, relation=relation))
        claims = []
        for c in self.claims:
            extra = tuple(replace(h, relation=sub(h.relation)) for h in c.extra if sub(h.relation) != sp.true)
            lhs = None if c.lhs is None else sub(c.lhs)
            kept = {h.name for h in hypotheses}
            claims.append(replace(c, bound=sub(c.bound), extra=extra, lhs=lhs,
                                  without=tuple(w for w in c.without if w in kept)))
        return replace(
            self,
            name=name or self.name,
            dynamics={k: sub(v) for k, v in self.dynamics.items()},
            lyapunov=sub(self.lyapunov),
            signals=drop(self.signals),
            unknowns=drop(self.unknowns),
            design=drop(self.design),
            hypotheses=tuple(hypotheses),
            claims=tuple(claims),
            coordinates={k: sub(v) for k, v in self.coordinates.items()},
            mass=(self.mass[0], self.mass[1].applyfunc(sub)) if self.mass else (),
        )
