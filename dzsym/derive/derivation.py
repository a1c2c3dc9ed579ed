"""The declaration of a Lyapunov derivation and the chain rule along its closed loop.

A :class:`Derivation` is pointwise: the states are the error coordinates the Lyapunov candidate
depends on (``s``, estimates, observer errors), their rates are the closed-loop dynamics with the
laws substituted, and the values of unknown functions at the current point (``Y_i(x, t)``,
``u_fd``, ``d(v)``, ``G(x)`` ...) are *signals*: free real symbols constrained only by the
hypotheses. A claim ``V' <= W`` is then an inequality over all states, signals and parameters that
satisfy the hypotheses.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import sympy as sp

from dzsym.errors import DerivationError
from dzsym.model.filtered_error import sat

__all__ = ["Assumption", "Claim", "Derivation", "SUPPORTED_FUNCTIONS", "PROVED", "REFUTED", "UNKNOWN"]

PROVED, REFUTED, UNKNOWN = "proved", "refuted", "unknown"


def exact(expr):
    """``expr`` with every float replaced by the decimal it prints as, an exact rational.

    Provers decide exact statements: ``0.1 * 1.05`` in binary is not ``0.105``, and a claim that
    holds with equality on a boundary would be refuted by rounding alone.
    """
    expr = sp.sympify(expr)
    floats = expr.atoms(sp.Float)
    return expr.xreplace({f: sp.Rational(repr(float(f))) for f in floats}) if floats else expr

#: The expression nodes a derivation may use; the provers translate each of them.
SUPPORTED_FUNCTIONS = (sp.Abs, sp.sign, sat, sp.Piecewise, sp.Min, sp.Max, sp.Heaviside)
_BOOLEAN = (sp.core.relational.Relational, sp.logic.boolalg.BooleanFunction)


@dataclass(frozen=True)
class Assumption:
    """A named fact: an inequality or a boolean combination of inequalities."""

    name: str
    relation: sp.Basic
    statement: str = ""

    def __post_init__(self):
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
    """

    id: str
    bound: sp.Expr
    statement: str = ""
    expect: str = PROVED
    without: tuple = ()
    extra: tuple = ()
    lhs: sp.Expr | None = None

    def __post_init__(self):
        if self.expect not in (PROVED, REFUTED):
            raise DerivationError(f"claim {self.id!r}: expect={self.expect!r} must be 'proved' or 'refuted'")
        object.__setattr__(self, "bound", exact(self.bound))
        if self.lhs is not None:
            object.__setattr__(self, "lhs", exact(self.lhs))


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

    def __post_init__(self):
        object.__setattr__(self, "dynamics", {k: exact(v) for k, v in dict(self.dynamics).items()})
        object.__setattr__(self, "lyapunov", exact(self.lyapunov))
        for role in ("signals", "unknowns", "design", "hypotheses", "claims"):
            object.__setattr__(self, role, tuple(getattr(self, role)))
        self.validate()

    # -- declaration checks ------------------------------------------------------------------
    @property
    def states(self) -> tuple:
        return tuple(self.dynamics)

    @property
    def declared(self) -> set:
        return set(self.states) | set(self.signals) | set(self.unknowns) | set(self.design)

    def _check_symbols(self, where: str, expr) -> None:
        undeclared = sorted(str(s) for s in sp.sympify(expr).free_symbols - self.declared)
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
                    f" (in {node}); a pointwise derivation may use Abs, sign, sat, Piecewise, Min, Max and "
                    "Heaviside: replace a smooth known function by a signal symbol for its value"
                )

    def validate(self) -> None:
        names = [s for s in self.states if not isinstance(s, sp.Symbol)]
        if names:
            raise DerivationError(f"derivation {self.name!r}: states must be Symbols, got {names}")
        parts = [(f"rate of {state}", rate) for state, rate in self.dynamics.items()]
        parts.append(("the Lyapunov candidate", self.lyapunov))
        parts += [(f"hypothesis {h.name!r}", h.relation) for h in self.hypotheses]
        for claim in self.claims:
            parts.append((f"claim {claim.id!r}", claim.bound))
            if claim.lhs is not None:
                parts.append((f"claim {claim.id!r} left side", claim.lhs))
            parts += [(f"claim {claim.id!r} hypothesis {h.name!r}", h.relation) for h in claim.extra]
            unknown = set(claim.without) - {h.name for h in self.hypotheses}
            if unknown:
                raise DerivationError(f"claim {claim.id!r} drops unknown hypothesis {sorted(unknown)}")
        for where, expr in parts:
            self._check_symbols(where, expr)
            self._check_functions(where, expr)
        ids = [claim.id for claim in self.claims]
        if len(ids) != len(set(ids)):
            raise DerivationError(f"derivation {self.name!r} has duplicate claim ids {ids}")

    # -- the chain rule --------------------------------------------------------------------
    def lyapunov_rate(self) -> sp.Expr:
        """``V' = sum_i dV/dx_i x_i'`` along the closed loop."""
        return sum(sp.diff(self.lyapunov, state) * rate for state, rate in self.dynamics.items())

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
        )
