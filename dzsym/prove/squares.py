"""Completing the square: a claim's residual maximized over the variables it is quadratic in.

An ultimate-boundedness claim ``V' <= -c0 V + d0`` of a sigma-modification law holds because of
Young's inequality (``-sigma theta_tilde thetahat <= -sigma theta_tilde^2/2 + sigma theta^2/2``,
``s d/m <= k s^2/2 + d^2/(2 k m^2)``): the residual ``R = V' + c0 V - d0`` is, for each state, a
concave quadratic whose maximum is what the paper bounds. z3 and cvc5 search for that maximum
among products of a dozen parameters and give up; done by hand it is one line per variable.

Method (sound: every step keeps an upper bound of ``R``):

1. ``R`` is split where it is nonsmooth (``sat``, ``sign``, ``Piecewise``, ...: the provers' region
   split) and where a ``Min`` or ``Max`` switches (``Min(a, b, c)`` is ``a`` where ``a <= b`` and
   ``a <= c``, and so on: a cover). The region's conditions join the claim's hypotheses.
2. A variable ``z`` that no hypothesis or condition mentions, in which the residual is a quadratic
   ``alpha z^2 + beta z + gamma`` with ``alpha`` free of the variables still to eliminate, is
   eliminated: where ``alpha < 0`` (decided by z3: the hypotheses and ``alpha >= 0`` are
   unsatisfiable), ``max_z R = gamma - beta^2/(4 alpha)`` over every real ``z`` (a state declared
   positive only ranges over less, so the bound still holds). Variables are taken while one
   qualifies.
3. What is left, ``R* <= 0`` over the remaining variables and the parameters, is decided as a claim
   of its own under the same hypotheses and conditions (regions, z3, cvc5, as every claim).

Every piece proved proves the claim: ``R <= R* <= 0`` on each piece, and the pieces cover every
point. A piece that is not proved proves nothing (the maximum over an eliminated variable may lie
where no hypothesis holds, so a counterexample to ``R* <= 0`` is not one to the claim): the tactic
then answers nothing and the claim keeps its verdict from the provers.
"""

from __future__ import annotations

import time

import sympy as sp

from dzsym.derive.derivation import PROVED, Assumption, Claim, Derivation
from dzsym.errors import DzsymError
from dzsym.prove.check import ProverSettings, _verdict, premise_conflict, prove_inequality
from dzsym.prove.regions import conjuncts, split_regions

__all__ = ["SquaresOutcome", "complete_squares", "min_max_pieces"]

#: The most pieces (regions times Min/Max branches) the tactic decides before it gives up.
MAX_PIECES = 16


def min_max_pieces(expr) -> list:
    """``[(conditions, expression without Min/Max)]`` covering every point (innermost atom first)."""
    pending, done = [((), sp.sympify(expr))], []
    while pending:
        conditions, current = pending.pop()
        atoms = [a for a in current.atoms(sp.Min, sp.Max) if not a.args[0].has(sp.Min, sp.Max)
                 and not any(arg.has(sp.Min, sp.Max) for arg in a.args)]
        if not atoms:
            done.append((conditions, current))
            if len(done) > MAX_PIECES:
                raise ValueError(f"more than {MAX_PIECES} Min/Max pieces")
            continue
        atom = min(atoms, key=sp.default_sort_key)
        for chosen in atom.args:
            others = [arg for arg in atom.args if arg is not chosen]
            facts = tuple((chosen <= o) if isinstance(atom, sp.Min) else (chosen >= o) for o in others)
            pending.append((conditions + facts, current.xreplace({atom: chosen})))
    return done


class SquaresOutcome:
    """What :func:`complete_squares` did: the eliminated variables and the pieces' verdicts."""

    def __init__(self, proved: bool, eliminated: tuple, pieces: list, reason: str = ""):
        self.proved, self.eliminated, self.pieces, self.reason = proved, eliminated, pieces, reason

    def describe(self) -> str:
        methods = sorted({p.method for p in self.pieces})
        return (f"completing the square in {', '.join(map(str, self.eliminated))} on {len(self.pieces)} piece(s); "
                f"the maxima decided by {'; '.join(methods)}")


def _alpha_negative(alpha, facts, symbols, timeout) -> bool:
    nonnegative = sp.sympify(alpha) >= 0
    if nonnegative in (sp.true, sp.false):  # sympy's sign reasoning decided it from the assumptions
        return nonnegative == sp.false
    hypotheses = [Assumption(f"fact {i}", f) for i, f in enumerate(facts) if f not in (sp.true, True)]
    hypotheses.append(Assumption("alpha >= 0", nonnegative))
    symbols = set(symbols) | sp.sympify(alpha).free_symbols
    # The facts with alpha >= 0 unsatisfiable: alpha < 0 wherever the facts hold.
    return premise_conflict(hypotheses, symbols, timeout, minimal=False) is not None


def _alpha_nonpositive(alpha, facts, symbols, timeout) -> bool:
    positive = sp.sympify(alpha) > 0
    if positive in (sp.true, sp.false):
        return positive == sp.false
    hypotheses = [Assumption(f"fact {i}", f) for i, f in enumerate(facts) if f not in (sp.true, True)]
    hypotheses.append(Assumption("alpha > 0", positive))
    return premise_conflict(hypotheses, set(symbols) | sp.sympify(alpha).free_symbols, timeout,
                            minimal=False) is not None


def _eliminate(residual, facts, candidates, timeout):
    """``(bound, eliminated)``: ``residual`` maximized over each candidate in turn (module notes)."""
    current, eliminated = sp.together(sp.expand(residual)), []
    symbols = set().union(*(sp.sympify(f).free_symbols for f in facts)) if facts else set()
    remaining = [z for z in candidates if z in current.free_symbols]
    progress = True
    while progress and remaining:
        progress = False
        numerator, denominator = sp.fraction(current)
        numerator = sp.expand(numerator)
        for z in list(remaining):
            if denominator.has(z):
                continue
            try:
                poly = sp.Poly(numerator, z)
            except sp.PolynomialError:
                continue
            if poly.degree() != 2:
                continue
            others = [y for y in remaining if y is not z]
            if any(poly.coeff_monomial(z**2).has(y) for y in others):
                continue
            # alpha factored (a product of signs z3 reads at once); beta and gamma only cancelled.
            a = sp.factor(poly.coeff_monomial(z**2)) / sp.factor(denominator)
            b, c = (sp.cancel(poly.coeff_monomial(z**k) / denominator) for k in (1, 0))
            if sp.expand(b) == 0 and _alpha_nonpositive(a, facts, symbols | current.free_symbols, timeout):
                current = sp.together(c)  # alpha z^2 + gamma <= gamma for every z when alpha <= 0
            elif _alpha_negative(a, facts, symbols | current.free_symbols, timeout):
                current = sp.together(c - b**2 / (4 * a))
            else:
                continue
            eliminated.append(z)
            remaining.remove(z)
            progress = True
            break  # the residual changed: its numerator is read again
    return sp.factor(current), tuple(eliminated)


def complete_squares(derivation: Derivation, claim: Claim, settings: ProverSettings | None = None):
    """Decide ``claim`` by completing the square (module notes); a :class:`SquaresOutcome`, or ``None``
    when the tactic does not apply (no variable to eliminate)."""
    settings = settings or ProverSettings()
    hypotheses = derivation.hypotheses_for(claim)
    facts = [c for h in hypotheses for c in conjuncts(h.relation)]
    in_facts = set().union(*(sp.sympify(f).free_symbols for f in facts)) if facts else set()
    candidates = [z for z in (*derivation.states, *derivation.signals, *derivation.unknowns) if z not in in_facts]
    residual = derivation.residual(claim)
    try:
        regions = split_regions(residual, max_regions=MAX_PIECES)
        pieces = [(tuple(r.conditions) + extra, expr) for r in regions for extra, expr in min_max_pieces(r.residual)]
    except (DzsymError, TypeError, ValueError):  # too many switches, or an atom without pieces: no tactic
        return None
    if len(pieces) > MAX_PIECES:
        return None
    decided, eliminated_all = [], []
    for index, (conditions, expr) in enumerate(pieces):
        local = facts + [c for cond in conditions for c in conjuncts(cond)]
        local_in = set().union(*(sp.sympify(f).free_symbols for f in local)) if local else set()
        bound, eliminated = _eliminate(expr, local, [z for z in candidates if z not in local_in],
                                       settings.query_timeout)
        if not eliminated:
            return None
        eliminated_all.extend(z for z in eliminated if z not in eliminated_all)
        extra = tuple(Assumption(f"condition {k + 1}", c) for k, c in enumerate(conditions))
        verdict = prove_inequality(f"{derivation.name}:{claim.id} maximum {index + 1}", derivation.source, bound,
                                   sp.Integer(0), tuple(hypotheses) + extra, settings)
        decided.append(verdict)
        if verdict.verdict != PROVED:
            return SquaresOutcome(False, tuple(eliminated_all), decided,
                                  f"piece {index + 1} ({' & '.join(map(str, conditions)) or 'everywhere'}): "
                                  f"{verdict.verdict}")
    return SquaresOutcome(True, tuple(eliminated_all), decided)


def squares_verdict(derivation: Derivation, claim: Claim, settings: ProverSettings | None = None,
                    *, before: str = ""):
    """The verdict ``proved`` by :func:`complete_squares`, or ``None`` when it does not prove the claim."""
    started = time.perf_counter()
    try:
        outcome = complete_squares(derivation, claim, settings)
    except (DzsymError, sp.PolynomialError, TypeError, ValueError, ZeroDivisionError):
        return None  # the tactic failed on this claim: it keeps the provers' verdict
    if outcome is None or not outcome.proved:
        return None
    state = {"lhs": derivation.lhs(claim), "residual": derivation.residual(claim)}
    note = f"the provers alone: {before}" if before else ""
    return _verdict(derivation, claim, time.perf_counter() - started, state, PROVED, outcome.describe(),
                    note=note, extras={"completed_squares": [str(z) for z in outcome.eliminated]})

