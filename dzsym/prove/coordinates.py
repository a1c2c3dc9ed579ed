"""The coordinates a claim is decided in: the derivation's declared ones, or a change of variables the
prover finds, so that a proof does not depend on how the user wrote the coordinates.

Notes
-----
z3's nonlinear arithmetic is sensitive to the form of a problem: theorem 1 of paper 000 stated in the
raw error coordinates ``(x_tilde_1, x_tilde_2, x_tilde_3)`` has ``s = lambda^2 x_tilde_1 + 2 lambda
x_tilde_2 + x_tilde_3`` inside every ``sat``, ``Abs`` and switching condition and in every product,
and z3 times out where the same claim in ``s`` is decided in seconds. The search here looks for
such combinations: every argument of a nonsmooth function, every side of a comparison (the
hypotheses and the switching conditions) and every base of a power that is affine in two or more
variables free of sign assumptions. Each is tried as a new coordinate
(:func:`~dzsym.derive.coordinates.change_of_variables`, which checks that the map is invertible);
one is kept when the claim in the new coordinates has fewer variables, i.e. when the old ones
appear (at least partly) only through the combination. The combinations kept together form one
change, checked invertible again as a whole.

Soundness: the change is a bijection on the claim's domain, so a proof in the new coordinates is a
proof of the claim; a point found in them is mapped back (:meth:`ClaimFrame.original_point`) and
re-evaluated on the original residual and hypotheses before it counts.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from dzsym.derive.coordinates import ChangeOfVariables, change_of_variables, free_real
from dzsym.errors import DerivationError
from dzsym.model.semantics import SPLITTABLE
from dzsym.prove.regions import conjuncts

__all__ = ["ClaimFrame", "claim_frame", "find_change_of_variables", "linear_combinations"]

_NONSMOOTH = (*SPLITTABLE, sp.Abs, sp.Min, sp.Max)


@dataclass(frozen=True)
class ClaimFrame:
    """A claim as the prover decides it: its residual, hypotheses and facts in the chosen coordinates,
    with the original ones for confirming a counterexample.

    ``change`` is ``None`` when the claim is decided as written.
    """

    residual: sp.Expr
    relations: tuple
    facts: tuple
    original_residual: sp.Expr
    original_relations: tuple
    change: ChangeOfVariables | None = None

    @property
    def symbols(self) -> set:
        return _symbols(self.residual, self.relations)

    @property
    def original_symbols(self) -> set:
        return _symbols(self.original_residual, self.original_relations)

    def original_point(self, point: dict) -> dict:
        """``point`` (in the decided coordinates) in the claim's own variables."""
        if self.change is None:
            return point
        return self.change.to_original(point, self.original_symbols)

    def describe(self) -> str:
        return "" if self.change is None else self.change.describe()


def _symbols(residual, relations) -> set:
    return sp.sympify(residual).free_symbols.union(*(sp.sympify(r).free_symbols for r in relations))


def claim_frame(residual, relations, facts, *, declared: ChangeOfVariables | None = None, find=True) -> ClaimFrame:
    """The frame a claim is decided in: ``declared`` if given, else a found change (``find``), else as written."""
    relations, facts = tuple(relations), tuple(facts)
    change = declared
    if change is None and find:
        change = find_change_of_variables(residual, relations)
    if change is None:
        return ClaimFrame(residual, relations, facts, residual, relations)
    new_relations = tuple(change.apply_relation(r) for r in relations)
    new_facts = tuple(c for relation in new_relations for c in conjuncts(relation))
    return ClaimFrame(change.apply(residual), new_relations, new_facts, residual, relations, change)


def linear_combinations(*exprs) -> list:
    """The distinct combinations ``sum_i a_i x_i`` of two or more free real variables that appear
    affinely in a nonsmooth argument, a comparison or a power's base of ``exprs``, most frequent
    first; each normalised so that its simplest coefficient is 1 (which must be provably nonzero)."""
    counts: dict = {}
    for expr in exprs:
        for node in sp.preorder_traversal(sp.sympify(expr)):
            for piece in _pieces_of(node):
                combination = _normalised(piece)
                if combination is not None:
                    key = sp.srepr(combination[0])
                    found = counts.setdefault(key, [0, combination])
                    found[0] += 1
    ranked = sorted(counts.values(), key=lambda item: (-item[0], sp.default_sort_key(item[1][0])))
    return [combination for _, combination in ranked]


def _pieces_of(node) -> list:
    if isinstance(node, sp.Piecewise):
        return []  # its conditions are Relationals, visited on their own
    if isinstance(node, _NONSMOOTH):
        candidates = list(node.args)
    elif isinstance(node, sp.core.relational.Relational):
        candidates = [node.lhs - node.rhs]
    elif isinstance(node, sp.Pow) and isinstance(node.base, sp.Add):
        candidates = [node.base]
    else:
        return []
    found = []
    for candidate in candidates:
        found.append(candidate)
        if isinstance(candidate, sp.Mul):
            found += [f for f in candidate.args if isinstance(f, sp.Add)]
    return found


def _normalised(expr):
    """``(combination, variable with coefficient 1)`` for the linear part of ``expr`` in its free real
    variables (two or more, with coefficients free of them), else ``None``."""
    variables = sorted((s for s in expr.free_symbols if free_real(s)), key=str)
    if len(variables) < 2:
        return None
    try:
        matrix, _ = sp.linear_eq_to_matrix([sp.expand(expr)], variables)
    except (sp.PolynomialError, ValueError):
        return None
    if matrix.free_symbols & set(variables):
        return None
    used = [(c, v) for c, v in zip(matrix, variables) if c != 0]
    if len(used) < 2:
        return None
    nonzero = [(sp.count_ops(c), i) for i, (c, _) in enumerate(used) if c.is_nonzero]
    if not nonzero:
        return None
    _, pivot = min(nonzero, key=lambda item: (item[0], -item[1]))
    scale = used[pivot][0]
    combination = sp.expand(sum(sp.cancel(c / scale) * v for c, v in used))
    return combination, used[pivot][1]


def _fresh(taken: set, index: int) -> sp.Symbol:
    name = f"sigma_{index}"
    while name in taken:
        name += "_"
    return sp.Symbol(name, real=True)


def find_change_of_variables(residual, relations=()) -> ChangeOfVariables | None:
    """An invertible change to new coordinates in which the claim has fewer variables, or ``None``.

    See the module notes for the search; the result is checked invertible by
    :func:`~dzsym.derive.coordinates.change_of_variables`.
    """
    relations = tuple(relations)
    symbols = _symbols(residual, relations)
    taken = {s.name for s in symbols}
    state = {"count": len(symbols), "chosen": {}, "pivots": [], "best": None}

    def attempt(additions) -> bool:
        """Keep the chosen combinations plus ``additions`` if together they leave fewer variables."""
        trial, pivots = dict(state["chosen"]), list(state["pivots"])
        for combination, pivot in additions:  # a pivot already replaced: another variable is chosen
            new = _fresh(taken | {s.name for s in trial}, len(trial) + 1)
            trial[new] = combination
            pivots.append(pivot)
        if len(trial) == len(state["chosen"]):
            return False
        try:
            change = change_of_variables(trial, sorted(symbols, key=str), prefer=pivots,
                                         field="found coordinates", origin="found by the prover")
        except DerivationError:
            return False  # not invertible together with those kept, or no variable left to replace
        count = len(_symbols(change.apply(residual), [change.apply_relation(r) for r in relations]))
        if count >= state["count"]:
            return False
        state.update(count=count, chosen=trial, pivots=pivots, best=change)
        return True

    remaining = linear_combinations(residual, *relations)
    improved = True
    while improved:  # again after each success: a combination may only pay once another is a coordinate
        improved = False
        for candidate in list(remaining):
            if attempt([candidate]):
                remaining.remove(candidate)
                improved = True
    if remaining:  # combinations that pay only together (each alone leaves as many variables)
        attempt(remaining)
    best = state["best"]
    return best
