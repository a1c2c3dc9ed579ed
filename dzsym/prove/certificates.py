"""Finding a certificate for a proved claim, region by region, for :mod:`dzsym.prove.certificate_check`.

Notes
-----
The tree follows the prover's split (:func:`dzsym.prove.regions.split_regions`: the innermost
``sat``, ``sign``, ``Heaviside`` or ``Piecewise`` first). A piece whose conditions contradict each
other gets an ``infeasible`` leaf when the search below finds the contradiction, else it is split
like any other. At a leaf:

* each ``Abs`` whose argument has a sign the premises force is split (the other piece infeasible);
  the others are named by a fresh ``a >= 0`` with ``a >= x`` and ``a >= -x``;
* a greedy search reads premises ``g >= 0`` as slacks ``g = t``, each time the premise and the
  variable that leave the fewest terms of ``-(V' - W)`` without an evident sign, until none is left
  (the sign argument, written out step by step);
* failing that, the part of ``-(V' - W)`` quadratic in its unsigned variables is tried as a Gram
  block ``z^T G z`` (``G``'s entries in the signed parameters), the rest by sign;
* failing all, the leaf is the solver's word, naming the solver and why.
"""

from __future__ import annotations

import concurrent.futures
import functools
import itertools
import json
import multiprocessing
import os
import time
from pathlib import Path

import sympy as sp

from dzsym.files import atomic_write_text
from dzsym.interrupts import ProcessPool
from dzsym.prove.certificate_check import (
    FORMAT,
    VERSION,
    Reader,
    Rejected,
    apply_coordinates,
    apply_state,
    check_certificate,
    claim_statement,
    evident_sign,
    gram_value,
    multiply_premise,
    normalise,
    pieces_of,
    premise_text,
    solve_premise,
    substitute_premise,
)
from dzsym.prove.coordinates import find_change_of_variables
from dzsym.prove.regions import _innermost_atom

__all__ = [
    "certificate_name",
    "certificate_summary",
    "certify",
    "find_certificate",
    "summary_line",
    "write_certificates",
]

#: The checker's evident sign, remembered: the search asks it of the same terms again and again.
_sign = functools.lru_cache(maxsize=1 << 17)(evident_sign)
_MAX_STEPS = 40
_ABS_DEPTH = 2
#: Multipliers tried after a substitution that gains nothing by itself; bad terms at most for a Gram block.
_LOOKAHEAD = 8
_GRAM_BAD = 3
_TRACE = bool(os.environ.get("DZSYM_CERTIFICATE_TRACE"))


def _compound_denominator(expr) -> bool:
    return any(isinstance(n, sp.Pow) and n.exp.is_negative and not isinstance(n.base, sp.Symbol)
               for n in sp.preorder_traversal(expr))


def _bad_terms(expr) -> int:
    """Terms of ``expr``'s numerator without an evident nonnegative sign (the denominator must have one)."""
    expr = sp.expand(expr)
    if not _compound_denominator(expr):
        return sum(_sign(t) not in ("pos", "nonneg", "zero") for t in sp.Add.make_args(expr))
    numerator, denominator = sp.fraction(sp.together(expr))
    if _sign(denominator) != "pos":
        return 10**6
    return sum(_sign(t) not in ("pos", "nonneg", "zero") for t in sp.Add.make_args(sp.expand(numerator)))


_GOOD = ("pos", "nonneg", "zero")


def _good_term(term) -> bool:
    """Whether one term has an evident nonnegative sign."""
    return _sign(term) in _GOOD


@functools.lru_cache(maxsize=1 << 17)
def _good_monomial(monomial, positive: bool) -> bool:
    """Whether ``c * monomial`` has an evident nonnegative sign, for any rational ``c`` of that sign (a term's
    sign depends on its coefficient's sign alone: the monomials recur across the candidates of a search)."""
    return _good_term(monomial if positive else -monomial)


def _good(monomial, coefficient) -> bool:
    if coefficient.is_Rational:
        return _good_monomial(monomial, bool(coefficient > 0))
    return _good_term(coefficient * monomial)


class _Target:
    """``-R`` as its expanded terms ``{monomial: coefficient}``, so that a candidate step is scored by
    expanding only the terms it changes, not all of ``-R`` again; where ``-R`` (or what a step brings)
    has a compound denominator it is kept whole and scored after ``together`` (:func:`_bad_terms`)."""

    def __init__(self, expr=None, terms=None):
        if terms is None and not _compound_denominator(expr):
            terms = dict(sp.expand(expr).as_coefficients_dict())
        self._expr, self.terms = expr, terms

    @property
    def expr(self):
        if self._expr is None:
            self._expr = sp.Add(*(c * m for m, c in self.terms.items()))
        return self._expr

    def bad(self) -> int:
        """:func:`_bad_terms` of ``-R``."""
        if self.terms is None:
            return _bad_terms(self.expr)
        return sum(1 for m, c in self.terms.items() if c != 0 and not _good(m, c))

    def bad_terms(self) -> list:
        """The terms without an evident sign, in sympy's order of the expanded sum's terms."""
        if self.terms is None:
            return [t for t in sp.Add.make_args(sp.expand(self.expr)) if not _good_term(t)]
        bad = [c * m for m, c in self.terms.items() if c != 0 and not _good(m, c)]
        return sorted(bad, key=functools.cmp_to_key(sp.Basic.compare))

    def _merged(self, kept, extra):
        if _compound_denominator(extra):
            return _Target(sp.Add(*(c * m for m, c in kept.items())) + extra)
        merged = dict(kept)
        for m, c in sp.expand(extra).as_coefficients_dict().items():
            merged[m] = merged.get(m, 0) + c
        return _Target(terms=merged)

    def substituted(self, variable, value) -> _Target:
        """``-R`` with ``value`` for ``variable``: only the terms that name it are expanded again."""
        if self.terms is None:
            return _Target(self.expr.xreplace({variable: value}))
        kept = {m: c for m, c in self.terms.items() if variable not in m.free_symbols}
        moved = sp.Add(*(c * m for m, c in self.terms.items() if variable in m.free_symbols))
        return self._merged(kept, moved.xreplace({variable: value}))

    def minus(self, product) -> _Target:
        """``-R - product`` (a multiplier times a premise added to ``R``)."""
        if self.terms is None:
            return _Target(self.expr - product)
        return self._merged(self.terms, -product)


def _distance(premise) -> int:
    """How many terms of a premise keep it from being evidently violated."""
    g, op = premise
    terms = sp.Add.make_args(sp.expand(g))
    wrong = sum(_sign(t) not in ("neg", "nonpos", "zero") for t in terms)
    return wrong if op != "==" else min(wrong, sum(_sign(t) not in ("pos", "nonneg", "zero") for t in terms))


def _violation(premises) -> tuple | None:
    """The first premise the assumptions alone contradict."""
    for g, op in premises:
        sign = _sign(g)
        if sign == "neg" or (op == ">" and sign in ("nonpos", "zero")) or (op == "==" and sign in ("pos", "neg")):
            return g, op
    return None


class _Names:
    """Fresh names for one node of the tree: ``t_<path>_<n>``, the node's path (its branch at each split) in
    the name, so that nodes found apart (in other processes) never share one and the names do not depend
    on the order the nodes were found in."""

    def __init__(self, taken, path=()):
        self.taken, self.count = {getattr(s, "name", s) for s in taken}, 0
        self.middle = "".join(f"{i}_" for i in path)

    def __call__(self, stem):
        self.count += 1
        name = f"{stem}_{self.middle}{self.count}"
        while name in self.taken:
            self.count += 1
            name = f"{stem}_{self.middle}{self.count}"
        self.taken.add(name)
        return name


def _candidates(state, wanted):
    """``(premise, variable)`` pairs a step may use: linear in a variable of ``wanted``, coefficient of evident sign."""
    for premise in state[1]:
        g = premise[0]
        numerator, denominator = sp.fraction(sp.together(g)) if _compound_denominator(g) else (g, sp.S.One)
        for variable in sorted(g.free_symbols & wanted, key=str):
            if variable in denominator.free_symbols:
                continue
            poly = sp.Poly(sp.expand(numerator), variable)
            if poly.degree() == 1 and _sign(poly.all_coeffs()[0]) in ("pos", "neg"):
                yield premise, variable


def _unsigned(expr) -> set:
    return {s for s in expr.free_symbols if not (s.is_positive or s.is_negative or s.is_nonnegative
                                                  or s.is_nonpositive)}


def _search(state, names, goal):
    """Greedy substitutions towards ``goal`` (``sign``: -R evident; ``infeasible``: a premise violated)."""
    steps, stalled = [], 0
    for _ in range(_MAX_STEPS):
        residual, premises = state
        if goal == "infeasible":
            violated = _violation(premises)
            if violated is not None:
                return state, steps, violated
            if not premises:
                return None
            score = min(_distance(p) for p in premises)
            wanted = set().union(*(g.free_symbols for g, _ in premises))
        else:
            state = _open_bounds(state, steps, names)
            residual, premises = state
            target = _Target(-residual)
            score = target.bad()
            if score == 0:
                return state, steps, None
            gram = _gram(residual) if score <= _GRAM_BAD else None
            if gram is not None:
                return state, steps, gram
            if target.terms is not None:
                wanted = set().union(*(t.free_symbols for t in target.bad_terms()))
            else:
                numerator = sp.expand(sp.fraction(sp.together(sp.expand(-residual)))[0])
                wanted = set().union(*(t.free_symbols for t in sp.Add.make_args(numerator) if not _good_term(t)))
        best = None
        unsigned = _unsigned(sp.sympify(residual))
        for premise, variable in _candidates(state, wanted):
            slack = None if premise[1] == "==" else sp.Symbol("t_trial", **({"positive": True} if premise[1] == ">"
                                                                             else {"nonnegative": True}))
            try:
                if goal == "infeasible":
                    trial = substitute_premise(state, premise, variable, slack)
                    rank = (0 if _violation(trial[1]) else min((_distance(p) for p in trial[1]), default=10**6),
                            variable not in _unsigned(premise[0]), len(steps))
                else:  # scored on the residual alone: the premises follow only for the step taken
                    value = solve_premise(premise, variable, slack)
                    after = target.substituted(variable, value)
                    bad = after.bad()
                    if bad >= score and bad <= score + 1:  # no gain by itself: does a multiplier then pay?
                        trial = substitute_premise(state, premise, variable, slack)
                        follow = itertools.islice(_multipliers(trial, after.bad_terms()), _LOOKAHEAD)
                        bad = min([bad + 0.5] + [after.minus(m * p[0]).bad() + 0.5 for p, m in follow])
                    rank = (bad, variable not in unsigned, len(steps))
            except Rejected:
                continue
            if best is None or rank < best[0]:
                best = (rank, premise, variable)
        if goal == "sign":
            for premise, multiplier in _multipliers(state, target.bad_terms()):
                rank = (target.minus(multiplier * premise[0]).bad(), False, len(steps))
                if rank[0] < score and (best is None or rank < best[0]):
                    best = (rank, premise, ("multiplier", multiplier))
        if _TRACE:
            print("STEP", goal, score, best and (best[0], premise_text(best[1]), best[2]))
        stalled = stalled + 1 if best is not None and best[0][0] >= score else 0
        if best is None or stalled > (1 if goal == "infeasible" else 3):
            if _TRACE:
                print("GAVE UP", goal, sp.expand(-residual) if goal == "sign" else "", [premise_text(p) for p in premises])
            return None  # no progress: give up rather than wander
        _, premise, variable = best
        if isinstance(variable, tuple):  # a multiplier
            state = multiply_premise(state, premise, variable[1])
            steps.append({"premise": premise_text(premise), "multiplier": sp.sstr(variable[1])})
            continue
        step = {"premise": premise_text(premise), "solve_for": str(variable)}
        slack = None
        if premise[1] != "==":
            step["slack"] = names("t")
            slack = sp.Symbol(step["slack"], **({"positive": True} if premise[1] == ">" else {"nonnegative": True}))
        state = substitute_premise(state, premise, variable, slack)
        steps.append(step)
    return None


def _open_bounds(state, steps, names):
    """Substitute ``x = (rest + t)/c`` for each premise ``c x - rest >= 0`` with ``x`` a positive variable that
    no other premise names, ``c > 0`` and ``rest >= 0`` evidently, and ``x`` only in good terms of ``-R``:
    a lower bound of a design value by signed quantities (``k* >= rho/m_min``) opened up, at no cost."""
    changed = True
    while changed:
        changed = False
        residual, premises = state
        target = sp.expand(-residual)
        good = [t for t in sp.Add.make_args(target) if _sign(t) in ("pos", "nonneg", "zero")]
        bad_symbols = set().union(*(t.free_symbols for t in sp.Add.make_args(target) if t not in good))
        for premise in premises:
            g, op = premise
            if op == "==" or _compound_denominator(g):
                continue
            for x in sorted(g.free_symbols, key=str):
                if not x.is_positive or x in bad_symbols or x not in target.free_symbols or any(
                        x in other[0].free_symbols for other in premises if other is not premise):
                    continue
                poly = sp.Poly(g, x)
                if poly.degree() != 1:
                    continue
                c, rest = poly.all_coeffs()
                if _sign(c) != "pos" or _sign(-rest) not in ("pos", "nonneg"):
                    continue
                slack_name = names("t")
                slack = sp.Symbol(slack_name, **({"positive": True} if op == ">" else {"nonnegative": True}))
                state = substitute_premise(state, premise, x, slack)
                steps.append({"premise": premise_text(premise), "solve_for": str(x), "slack": slack_name})
                changed = True
                break
            if changed:
                break
    return state


def _multipliers(state, bad):
    """``(premise, A)`` with ``A >= 0`` evidently such that ``A g`` has one of the ``bad`` terms of ``-R`` as a term."""
    seen = set()
    for premise in state[1]:
        if premise[1] == "==" or _compound_denominator(premise[0]):
            continue
        for term in sp.Add.make_args(sp.expand(premise[0])):
            if _sign(term) not in ("neg", "nonpos"):
                continue
            for b in bad:
                multiplier = sp.expand(b / term)
                if (premise, multiplier) not in seen and _sign(multiplier) in ("pos", "nonneg"):
                    seen.add((premise, multiplier))
                    yield premise, multiplier


def _gram(residual):
    """A Gram block for the part of ``-R`` quadratic in its unsigned variables, the rest by sign; or ``None``."""
    target = sp.expand(sp.fraction(sp.together(-residual))[0])
    free = sorted(_unsigned(target), key=str)
    if not free or len(free) > 8:
        return None
    quadratic, rest = sp.S.Zero, sp.S.Zero
    for term in sp.Add.make_args(target):
        degree = sp.Poly(term, *free).total_degree()
        if degree == 2:
            quadratic += term
        elif degree == 0:
            rest += term
        else:
            return None
    matrix = [[sp.expand(sp.diff(quadratic, a, b) / 2) for b in free] for a in free]
    denominator = sp.fraction(sp.together(-residual))[1]
    matrix = [[sp.cancel(entry / denominator) for entry in row] for row in matrix]
    try:
        gram_value(free, matrix)
    except Rejected:
        return None
    if _sign(rest / denominator) not in ("pos", "nonneg", "zero"):
        return None
    return {"basis": [str(v) for v in free], "matrix": [[sp.sstr(e) for e in row] for row in matrix]}


def _abs_atoms(state):
    residual, premises = state
    return sorted({a for e in [residual, *(g for g, _ in premises)] for a in sp.sympify(e).atoms(sp.Abs)},
                  key=sp.default_sort_key)


def _walk_leaves(nodes):
    for node in nodes:
        if "split" in node:
            yield from _walk_leaves(node["branches"])
        else:
            yield node


def _relevant(premises, seeds, rounds=2) -> list:
    """The premises linked to ``seeds`` (the new condition's) through shared variables, ``rounds`` deep."""
    symbols = set().union(*(g.free_symbols for g, _ in seeds)) if seeds else set()
    chosen = list(seeds)
    for _ in range(rounds):
        more = [p for p in premises if p not in chosen and p[0].free_symbols & symbols]
        chosen += more
        symbols |= set().union(*(g.free_symbols for g, _ in more)) if more else set()
    return chosen


def _infeasible_leaf(state, names, seeds=None):
    """An ``infeasible`` leaf for ``state`` (looking at the premises linked to ``seeds``), or ``None``."""
    residual, premises = state
    if seeds is not None:
        seeds = [p for p in seeds if p in premises]
        if not seeds:
            return None
        premises = _relevant(premises, seeds)
    abstractions = []
    for atom in _abs_atoms((sp.S.Zero, premises)):
        slack = sp.Symbol(names("a"), nonnegative=True)
        abstractions.append({"atom": sp.sstr(atom), "slack": slack.name})
        x = atom.args[0]
        residual, premises = apply_state((residual, premises + [(slack - x, ">="), (slack + x, ">=")]), {atom: slack})
    found = _search((residual, premises), names, "infeasible")
    if found is None:
        return None
    _, steps, violated = found
    return {"kind": "infeasible", "residual": sp.sstr(sp.expand(state[0])),
            "premises": sorted(premise_text(p) for p in state[1]), "abs": abstractions, "steps": steps,
            "violated": premise_text(violated)}


def _leaf(state, names, solver, depth=0):
    """A leaf for a region: Abs signs forced by the premises split, then the sign argument or a Gram block;
    failing that, the residual's first ``Abs`` split both ways (at most :data:`_ABS_DEPTH` deep)."""
    for atom in _abs_atoms(state):
        x = sp.expand(atom.args[0])
        if any(p[1] in (">=", ">") and sp.expand(p[0]) in (x, -x) for p in state[1]):
            continue  # its sign is a premise: read exactly below, no split needed
        table = pieces_of(atom)
        branches, empties = [], []
        for value, condition in table:
            branch = apply_state((state[0], state[1] + normalise(condition)), {atom: value})
            branches.append(branch)
            empties.append(_infeasible_leaf(branch, names, seeds=normalise(condition)))
        if any(empties):
            nodes = []
            for branch, empty in zip(branches, empties):
                nodes.append(empty if empty is not None else _leaf(branch, names, solver, depth))
            return {"split": sp.sstr(atom), "branches": nodes}
    residual, premises = state
    signs = []
    for atom in _abs_atoms(state):  # a premise that is +-x itself gives |x| exactly
        x = sp.expand(atom.args[0])
        known = next((p for p in premises if p[1] in (">=", ">") and sp.expand(p[0]) in (x, -x)), None)
        if known is not None:
            signs.append({"atom": sp.sstr(atom), "premise": premise_text(known)})
            residual, premises = apply_state((residual, premises), {atom: sp.expand(known[0])})
    abstractions = []
    for atom in _abs_atoms((residual, premises)):
        slack = sp.Symbol(names("a"), nonnegative=True)
        abstractions.append({"atom": sp.sstr(atom), "slack": slack.name})
        x = atom.args[0]
        residual, premises = apply_state((residual, premises + [(slack - x, ">="), (slack + x, ">=")]), {atom: slack})
    statement = {"residual": sp.sstr(sp.expand(state[0])), "premises": sorted(premise_text(p) for p in state[1]),
                 "abs_signs": signs, "abs": abstractions}
    found = _search((residual, premises), names, "sign")
    if found is not None:
        return {"kind": "sign", **statement, "steps": found[1], **({"gram": [found[2]]} if found[2] else {})}
    in_residual = sorted(sp.sympify(state[0]).atoms(sp.Abs), key=sp.default_sort_key)
    if in_residual and depth < _ABS_DEPTH:
        atom = in_residual[0]
        nodes = [_leaf(apply_state((state[0], state[1] + normalise(condition)), {atom: value}), names, solver,
                       depth + 1) for value, condition in pieces_of(atom)]
        if all(node.get("kind") != "solver" for node in _walk_leaves(nodes)):
            return {"split": sp.sstr(atom), "branches": nodes}
    return {"kind": "solver", "solver": solver, **statement,
            "reason": "no sign argument or Gram block found; the region rests on the solver's proof"}


def _node(task):
    """One node of the tree, from ``(state, seeds, path, taken, solver)``: ``("done", node)`` (an
    infeasible piece or a leaf), or ``("split", atom, children)`` with each child an ``empty`` node or
    ``(state, seeds)`` to be found in its turn (``seeds``: the piece's conditions, ``None`` at the root)."""
    state, seeds, path, taken, solver = task
    names = _Names(taken, path)
    if seeds:
        empty = _infeasible_leaf(state, names, seeds=seeds)
        if empty is not None:
            return "done", empty
    residual, premises = state
    atom = _innermost_atom(residual)
    if atom is None:
        return "done", _leaf(state, names, solver)
    children = []
    for value, condition in pieces_of(atom):
        if isinstance(condition, sp.logic.boolalg.BooleanFunction):
            condition = sp.simplify_logic(condition)
        if condition == sp.false:
            children.append({"kind": "empty"})
            continue
        new = apply_state((residual, premises + normalise(condition)), {atom: value})
        children.append((new, normalise(condition) if condition != sp.true else None))
    return "split", sp.sstr(atom), children


def _tree(state, taken, solver, jobs=1):
    """The certificate's tree from the region ``state``: nodes found one by one, or in ``jobs`` forked
    processes (a node's children are handed out as soon as it is split)."""
    found = {}

    def record(path, result, submit):
        found[path] = result
        if result[0] == "split":
            for index, child in enumerate(result[2]):
                if isinstance(child, tuple):
                    submit((child[0], child[1], (*path, index), taken, solver))

    root = (state, None, (), taken, solver)
    if jobs <= 1:
        pending = [root]
        while pending:
            task = pending.pop()
            record(task[2], _node(task), pending.append)
    else:
        with ProcessPool(jobs, multiprocessing.get_context("fork")) as executor:
            running = {}

            def submit(task):
                running[executor.submit(_node, task)] = task[2]

            submit(root)
            while running:
                done, _ = concurrent.futures.wait(running, return_when=concurrent.futures.FIRST_COMPLETED)
                for future in done:
                    record(running.pop(future), future.result(), submit)

    def assemble(path):
        result = found[path]
        if result[0] == "done":
            return result[1]
        return {"split": result[1], "branches": [child if isinstance(child, dict) else assemble((*path, index))
                                                 for index, child in enumerate(result[2])]}

    return assemble(())


def find_certificate(derivation, claim, *, law: str, solver: str = "z3", coordinates: bool = True,
                     jobs: int = 1) -> dict:
    """A certificate (a JSON-ready dict) for ``claim`` of ``derivation``, which the provers proved.

    ``law`` is how the checker finds the law again (a bundled name or a file path); with ``jobs > 1`` the
    regions are searched in that many forked processes (the same certificate as with one).
    """
    started = time.perf_counter()
    residual, premises = claim_statement(derivation, claim)
    symbols = residual.free_symbols.union(*(g.free_symbols for g, _ in premises))
    certificate = {"format": FORMAT, "version": VERSION, "law": law, "derivation": derivation.name,
                   "claim": claim.id, "statement": claim.statement, "coordinates": None}
    change = derivation.change_of_coordinates()
    if change is None and coordinates:
        change = find_change_of_variables(residual, [h.relation for h in derivation.hypotheses_for(claim)])
    state = (sp.expand(residual), premises)
    if change is not None:
        certificate["coordinates"] = {"definitions": [[str(n), sp.sstr(v)] for n, v in change.definitions],
                                      "replaced": [str(r) for r in change.replaced]}
        state = apply_coordinates(certificate, state, Reader(symbols))
    state = (sp.expand(state[0]), state[1])
    taken = frozenset(str(s) for s in symbols | set(change.new if change is not None else ()))
    if jobs > 1 and "fork" not in multiprocessing.get_all_start_methods():
        jobs = 1
    certificate["tree"] = _tree(state, taken, solver, jobs)
    certificate["seconds_to_find"] = round(time.perf_counter() - started, 3)
    return certificate


def certificate_name(derivation, claim) -> str:
    """The file a claim's certificate is written to: ``DERIVATION_CLAIM.json`` (other unsafe characters as ``_``)."""
    safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in f"{derivation.name}_{claim.id}")
    return f"{safe}.json"


def write_certificates(pairs, verdicts, directory, *, law_of, jobs: int = 1) -> list:
    """Write a certificate for every proved claim of ``pairs`` into ``directory``; returns the paths.

    ``law_of(derivation)`` names the law a checker loads the derivation from; ``jobs`` processes search
    each claim's regions.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for (derivation, claim), verdict in zip(pairs, verdicts):
        if verdict.verdict != "proved":
            continue
        certificate = find_certificate(derivation, claim, law=law_of(derivation),
                                       coordinates="coordinates" in verdict.extras
                                       or derivation.change_of_coordinates() is not None, jobs=jobs)
        path = directory / certificate_name(derivation, claim)
        atomic_write_text(path, json.dumps(certificate, indent=1) + "\n")
        paths.append(path)
    return paths


def certify(pairs, verdicts, directory, *, law_of, jobs: int = 1) -> dict:
    """Write a certificate for every proved claim and check it (:mod:`dzsym.prove.certificate_check`).

    Returns ``{(derivation name, claim id): summary}``, each summary the regions of the certificate's
    tree, how many the checker accepted, how many rest on a solver's word, and why any was not accepted.
    """
    summaries = {}
    for path in write_certificates(pairs, verdicts, directory, law_of=law_of, jobs=jobs):
        certificate = json.loads(path.read_text(encoding="utf-8"))
        derivation, claim = next((d, c) for d, c in pairs
                                 if d.name == certificate["derivation"] and c.id == certificate["claim"])
        result = check_certificate(certificate, derivation, claim)
        summaries[(derivation.name, claim.id)] = certificate_summary(result, path)
    return summaries


def certificate_summary(result, path=None) -> dict:
    """One certificate's check as plain data: regions certified and resting on a solver's word."""
    return {"claim": result.claim, "derivation": result.derivation, "accepted": result.accepted,
            "regions": len(result.leaves), "certified": result.certified, "solver_word": result.solver_word,
            "reason": result.reason, "file": None if path is None else str(path),
            "uncertified": [{"conditions": leaf.conditions, "kind": leaf.kind, "reason": leaf.reason}
                            for leaf in result.leaves if not leaf.accepted]}


def summary_line(summary) -> str:
    """``"7/7 regions by certificate, 0 on a solver's word"`` (and ``REJECTED`` with the reason)."""
    line = (f"{summary['certified']}/{summary['regions']} regions by certificate, "
            f"{summary['solver_word']} on a solver's word")
    return line if summary["accepted"] else f"certificate REJECTED ({summary['reason']}); {line}"
