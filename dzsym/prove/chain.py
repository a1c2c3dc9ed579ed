"""Chained claims: a conclusion decided from the claims it cites (``Claim(follows=...)``).

A paper proves ``V' <= -c0 V + d0`` in steps: ``V' <= W1`` (the law substituted, a cross term
bounded by Young's inequality), then ``W1 <= -c0 V + d0`` (``Claim(lhs=W1)``). Each step is a
claim of its own, decided as any other; the conclusion ``Claim(follows=("G1a", "G1b"))`` is then
decided from them, soundly:

1. every link is proved (a link that is itself chained is decided first; the derivation refuses a
   cycle);
2. each link's hypotheses are *discharged*: implied by the conclusion's own hypotheses and the
   inequalities of the links already discharged (a link proved under ``k* >= rho/m_min`` needs a
   conclusion that assumes it, or another link that establishes it). Links are taken in rounds
   until none is left or no round discharges one, so no link establishes a hypothesis of its own;
3. the links *compose*: the conclusion's inequality is implied by the links' inequalities and the
   conclusion's hypotheses, where ``V'`` is replaced by a fresh real symbol (``Vdot``). The
   implication holds for every value of that symbol, so in particular for ``V'``: no step of the
   composition may use what ``V'`` is, only what the links say of it. It is a small claim (a few
   terms, ``V'`` one symbol), decided by the same provers as every claim (regions, z3, cvc5,
   counterexamples confirmed exactly).

The conclusion is ``proved`` only when all three hold. Otherwise it is not proved, and the falsifier
is run on the conclusion as written (with ``V'`` itself): a counterexample it finds is confirmed
exactly and the conclusion is ``refuted``; else it is ``unknown``, with the broken link named. The
verdict's ``extras["chain"]`` lists each link with its verdict.
"""

from __future__ import annotations

import time
from fractions import Fraction

import sympy as sp

from dzsym.derive.derivation import PROVED, REFUTED, UNKNOWN, Assumption, Claim, Derivation
from dzsym.prove.check import ProverSettings, _verdict, confirm_counterexample, prove_inequality
from dzsym.prove.falsify import falsify
from dzsym.prove.regions import conjuncts

__all__ = ["RATE_SYMBOL", "chain_order", "decide_chain"]

#: The name of the fresh symbol that stands for ``V'`` in the composition.
RATE_SYMBOL = "Vdot"


def chain_order(pairs) -> list:
    """``pairs`` with every link of a chained claim before it (links not in ``pairs`` added), in order.

    Returns ``(derivation, claim, wanted)`` triples: ``wanted`` is False for a link decided only for
    a conclusion that cites it.
    """
    ordered, seen = [], set()

    def add(derivation, claim, wanted):
        key = (id(derivation), claim.id)
        if key in seen:
            if wanted:
                ordered[:] = [(d, c, w or (id(d), c.id) == key) for d, c, w in ordered]
            return
        for link in claim.follows:
            add(derivation, derivation.claim(link), False)
        seen.add(key)
        ordered.append((derivation, claim, wanted))

    for derivation, claim in pairs:
        add(derivation, claim, True)
    return ordered


def _rate_symbol(derivation: Derivation) -> sp.Symbol:
    taken = {str(s) for s in derivation.declared}
    name = RATE_SYMBOL
    while name in taken:
        name += "_"
    return sp.Symbol(name, real=True)


def _inequality(derivation: Derivation, claim: Claim, rate: sp.Symbol):
    """``lhs <= bound`` of ``claim`` with ``V'`` as the symbol ``rate``."""
    lhs = rate if claim.lhs is None else claim.lhs
    return sp.Le(lhs, claim.bound, evaluate=False)


def _implied(name: str, derivation: Derivation, facts: list, goal_lhs, goal_bound, settings, rate) -> object:
    """Decide ``facts => goal_lhs <= goal_bound`` as a claim of its own; returns its verdict."""
    hypotheses = []
    for index, (label, relation) in enumerate(facts):
        if relation in (sp.true, True):
            continue
        hypotheses.append(Assumption(f"{label} [{index}]", relation))
    symbols = set(sp.sympify(goal_lhs).free_symbols | sp.sympify(goal_bound).free_symbols)
    for h in hypotheses:
        symbols |= h.relation.free_symbols
    stray = symbols - (set(derivation.declared) | {rate})
    if stray:
        raise ValueError(f"composition uses undeclared symbols {sorted(map(str, stray))}")
    return prove_inequality(name, derivation.source, goal_lhs, goal_bound, hypotheses, settings)


def _conjunct_implied(relation, established: list) -> bool:
    """A hypothesis that is literally one of the established facts needs no solver."""
    return any(relation == fact for _, fact in established)


def decide_chain(derivation: Derivation, claim: Claim, links: dict, settings: ProverSettings | None = None):
    """The verdict of a chained ``claim`` from its links' verdicts ``{link id: Verdict}`` (module notes)."""
    settings = settings or ProverSettings()
    started = time.perf_counter()
    rate = _rate_symbol(derivation)
    chain = [{"claim": link, "verdict": links[link].verdict, "statement": derivation.claim(link).statement}
             for link in claim.follows]
    broken = [f"{link} is {links[link].verdict}" for link in claim.follows if links[link].verdict != PROVED]
    steps = []
    if not broken:
        broken, steps = _close(derivation, claim, settings, rate)
    text = ", ".join(f"{c['claim']} ({c['verdict']})" for c in chain)
    state = {"lhs": derivation.lhs(claim), "residual": derivation.residual(claim)}
    extras = {"chain": chain, "composition": steps}
    seconds = time.perf_counter() - started
    if not broken:
        return _verdict(derivation, claim, seconds, state, PROVED, f"chain of {text}; composition "
                        + "; ".join(steps), extras=extras,
                        note=f"follows from {', '.join(claim.follows)}: each proved, hypotheses discharged, "
                        "their inequalities imply it")
    reason = "; ".join(broken)
    point, value = _falsify(derivation, claim, settings)
    seconds = time.perf_counter() - started
    if value is not None:
        return _verdict(derivation, claim, seconds, state, REFUTED,
                        f"chain broken ({reason}); numeric falsification of the conclusion, confirmed exactly",
                        point=point, value=value, extras=extras,
                        note=f"the chain {text} does not close: {reason}")
    return _verdict(derivation, claim, seconds, state, UNKNOWN, f"chain of {text} does not close",
                    extras=extras, note=f"not proved: {reason}; no counterexample to the conclusion found")


def _close(derivation: Derivation, claim: Claim, settings, rate) -> tuple:
    """``(reasons the chain does not close, composition steps)``: discharge, then compose."""
    established = [(f"hypothesis {h.name!r}", h.relation) for h in derivation.hypotheses_for(claim)]
    pending = list(claim.follows)
    steps = []
    while pending:
        progressed = False
        for link_id in list(pending):
            link = derivation.claim(link_id)
            needs = [c for h in derivation.hypotheses_for(link) for c in conjuncts(h.relation)]
            if all(_discharged(derivation, claim, link_id, need, established, settings, rate, steps)
                   for need in needs):
                established.append((f"claim {link_id}", _inequality(derivation, link, rate)))
                pending.remove(link_id)
                progressed = True
        if not progressed:
            reason = (f"the hypotheses of {', '.join(pending)} are not discharged by the conclusion's hypotheses "
                      "and the other links")
            return [reason], steps
    lhs = rate if claim.lhs is None else claim.lhs
    # The links summed first: lhs_C - bound_C <= sum_i (lhs_i - bound_i) gives lhs_C - bound_C <= 0 from
    # the links alone, and for a chain V' <= W1 <= ... <= W_n the difference is identically zero.
    total = sum((_inequality(derivation, derivation.claim(link), rate).lhs
                 - _inequality(derivation, derivation.claim(link), rate).rhs) for link in claim.follows)
    hypotheses = [fact for fact in established if fact[0].startswith("hypothesis")]
    summed = _implied(f"{claim.id} from the sum of {'+'.join(claim.follows)}", derivation, hypotheses,
                      lhs - claim.bound, total, settings, rate)
    steps.append(f"{claim.id} - ({'+'.join(claim.follows)}) summed: {summed.verdict} ({summed.method})")
    if summed.verdict == PROVED:
        return [], steps
    goal = _implied(f"{claim.id} from {'+'.join(claim.follows)}", derivation, established,
                    lhs, claim.bound, settings, rate)
    steps.append(f"{'+'.join(claim.follows)} => {claim.id}: {goal.verdict} ({goal.method})")
    if goal.verdict != PROVED:
        return [f"the links do not imply the conclusion ({goal.verdict}"
                + (f", counterexample with {RATE_SYMBOL} free: {goal.counterexample}" if goal.counterexample else "")
                + ")"], steps
    return [], steps


def _discharged(derivation, claim, link_id, need, established, settings, rate, steps) -> bool:
    if _conjunct_implied(need, established):
        return True
    if not isinstance(need, (sp.LessThan, sp.GreaterThan)):  # strict or compound: only a literal match
        return False
    lhs, bound = (need.lhs, need.rhs) if isinstance(need, sp.LessThan) else (need.rhs, need.lhs)
    verdict = _implied(f"{link_id}'s {need}", derivation, established, lhs, bound, settings, rate)
    steps.append(f"{link_id}'s hypothesis {need}: {verdict.verdict}")
    return verdict.verdict == PROVED


def _falsify(derivation: Derivation, claim: Claim, settings):
    residual = derivation.residual(claim)
    relations = [h.relation for h in derivation.hypotheses_for(claim)]
    found = falsify(residual, relations, max_examples=settings.falsify_examples)
    if found is None:
        return None, None
    point = {s: Fraction(v) for s, v in found.items()}
    value = confirm_counterexample(residual, relations, point)
    return (point, value) if value is not None else (None, None)

