"""Splitting a nonsmooth residual into regions where it is smooth, and regions into blocks.

Notes
-----
``sat``, ``sign``, ``Heaviside`` and ``Piecewise`` (projection switches, the derivative of
``sat``) are split one atom at a time: each piece substitutes its value and adds its condition,
and the rest is simplified before the next atom is chosen, so pieces that collapse (inside the
boundary layer ``s_eps = 0`` and every projection switch multiplies zero) are not split further.
``Abs``, ``Min`` and ``Max`` stay: z3 handles them as ``If`` terms.

A region's residual, a sum of terms, is then cut into blocks that share no variables except
"hub" symbols (those in at least a third of the terms, such as ``s`` and ``eps``), with hypotheses
linking variables too. Proving every block ``<= 0`` proves the region (a sum of nonpositive terms
is nonpositive); a block that fails proves nothing, and the whole region is then asked at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from dzsym.errors import SolverError, UnsupportedExpressionError
from dzsym.model.semantics import SPLITTABLE, pieces

__all__ = ["Region", "Block", "RegionExplosion", "split_regions", "split_blocks", "conjuncts"]


class RegionExplosion(SolverError):
    """The case split passed its budget of regions; ``count`` says how many it had then."""

    def __init__(self, count: int, limit: int):
        self.count, self.limit = count, limit
        super().__init__(
            f"more than {limit} regions ({count} found or pending when the split stopped): the claim has too "
            f"many switches; raise ProverSettings(max_regions=...) or split the claim"
        )


@dataclass(frozen=True)
class Region:
    """A set of conditions and the (smooth up to Abs/Min/Max) residual that holds on it."""

    conditions: tuple
    residual: sp.Expr

    @property
    def label(self) -> str:
        return " & ".join(str(c) for c in self.conditions) or "everywhere"


@dataclass(frozen=True)
class Block:
    """Terms of a region's residual over their own variables, with the facts that touch them."""

    expression: sp.Expr
    facts: tuple
    variables: frozenset


def _pieces(atom):
    if isinstance(atom, sp.Piecewise) and atom.args[-1].cond != sp.true:
        raise UnsupportedExpressionError(
            f"Piecewise {atom} has no otherwise-branch: it is undefined somewhere, and a split into its pieces "
            "would leave those points out; add (value, True)"
        )
    return pieces(atom)


def _innermost_atom(expr):
    """A splittable atom whose arguments hold no other splittable atom (so pieces are smooth)."""
    splittable = SPLITTABLE
    candidates = [node for node in sp.preorder_traversal(expr) if isinstance(node, splittable)]
    # Switching functions of the filtered error first: their pieces make projection switches collapse.
    candidates.sort(key=lambda node: isinstance(node, sp.Piecewise))
    for node in candidates:
        inner = [a for a in sp.preorder_traversal(node) if a is not node and isinstance(a, splittable)]
        if isinstance(node, sp.Piecewise):
            inner = [a for piece in node.args for a in sp.preorder_traversal(piece.cond) if isinstance(a, splittable)]
        if not inner:
            return node
    return None


def split_regions(expr, *, feasible=None, max_regions=1024) -> list:
    """Split ``expr`` into :class:`Region` objects covering every point.

    ``feasible(conditions)`` may prune regions that are empty (it must answer ``False`` only when
    the conditions are provably contradictory, or the split stops being a cover).

    Raises
    ------
    RegionExplosion
        When the regions found and pending pass ``max_regions``.
    """
    regions = []
    pending = [((), sp.sympify(expr))]
    while pending:
        conditions, current = pending.pop()
        atom = _innermost_atom(current)
        if atom is None:
            regions.append(Region(conditions, current))
            if len(regions) + len(pending) > max_regions:
                raise RegionExplosion(len(regions) + len(pending), max_regions)
            continue
        if len(regions) + len(pending) > max_regions:
            raise RegionExplosion(len(regions) + len(pending), max_regions)
        for value, condition in _pieces(atom):
            condition = sp.simplify_logic(condition) if isinstance(condition, sp.logic.boolalg.Boolean) \
                and not isinstance(condition, sp.core.relational.Relational) else condition
            if condition == sp.false:
                continue
            new_conditions = conditions if condition == sp.true else conditions + (condition,)
            if feasible is not None and condition != sp.true and not feasible(new_conditions):
                continue
            pending.append((new_conditions, _on_surface(current.xreplace({atom: value}), condition)))
    return regions


def _on_surface(expr, condition):
    """On a piece ``c = 0`` (``sign`` and ``Heaviside`` at zero) eliminate one variable of ``c``.

    Exact on that piece, and it lets the residual collapse (``s_eps = 0`` on ``s = eps``) instead
    of being split again under every projection switch.
    """
    if not isinstance(condition, sp.Eq):
        return expr
    surface = sp.expand(condition.lhs - condition.rhs)
    for symbol in sorted(surface.free_symbols, key=str):
        if not surface.is_polynomial(symbol):
            continue  # |x| - 1 = 0, 1/x = 1 ...: no linear elimination; the region keeps its condition
        poly = sp.Poly(surface, symbol)
        if poly.degree() == 1 and poly.coeff_monomial(symbol).is_number:
            solution = sp.solve(surface, symbol)
            if len(solution) == 1:
                return expr.subs(symbol, solution[0])
    return expr


def conjuncts(relation) -> list:
    """The conjuncts of a boolean (``And`` flattened); anything else is one fact."""
    if isinstance(relation, sp.And):
        return [c for arg in relation.args for c in conjuncts(arg)]
    return [relation]


def split_blocks(residual, facts) -> list:
    """Cut ``residual`` into variable-disjoint :class:`Block` objects (see module notes)."""
    terms = sp.Add.make_args(sp.expand(residual))
    if len(terms) <= 1:
        return [Block(sp.Add(*terms), tuple(facts), frozenset(sp.sympify(residual).free_symbols))]
    counts: dict = {}
    for term in terms:
        for symbol in term.free_symbols:
            counts[symbol] = counts.get(symbol, 0) + 1
    hubs = {symbol for symbol, count in counts.items() if 3 * count >= len(terms)}
    parent: dict = {}

    def find(x):
        while parent.setdefault(x, x) != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    def link(symbols):
        symbols = [s for s in symbols if s not in hubs]
        for a, b in zip(symbols, symbols[1:]):
            parent[find(a)] = find(b)
        for a in symbols:
            find(a)

    for term in terms:
        link(sorted(term.free_symbols, key=str))
    for fact in facts:
        link(sorted(fact.free_symbols, key=str))
    groups: dict = {}
    for term in terms:
        own = [s for s in term.free_symbols if s not in hubs]
        key = find(own[0]) if own else None
        groups.setdefault(key, []).append(term)
    blocks = []
    for key, group in groups.items():
        expression = sp.Add(*group)
        members = {s for s in expression.free_symbols if s not in hubs}
        if key is not None:
            members |= {s for s in parent if find(s) == key}
        relevant = tuple(f for f in facts if f.free_symbols <= (members | hubs))
        blocks.append(Block(expression, relevant, frozenset(expression.free_symbols)))
    return blocks
