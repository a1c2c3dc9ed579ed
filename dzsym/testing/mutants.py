"""Edits of a law, the one catalogue of mutants: what ``dzsym mutate`` scores and the falsification study hunts.

A mutant is an edit of a case's law declaration (``case.law``) rebuilt with ``case.rebuild``, so one
edit reaches the proof and the simulated loop alike and the two cannot drift apart. A case that
declares no law (a loop written by hand, ``docs/examples/direct_law.py``) can still take the
whole-law transformations below, applied to its loop alone (the mutant then carries no derivations:
they would no longer be its loop's).

Single edits (:func:`mutants`, scored one by one by :mod:`dzsym.mutate`):

- ``flip``: the sign of each update law (estimates, observer) and of each additive term of the command;
- ``scale``: each design gain of the law multiplied by 1/2 and by 2, in one law at a time (the
  command, or one update law): "eps changed in one place" is one of them;
- ``swap``: ``s`` for ``s_eps`` in each update law (wherever sympy keeps ``s_eps``: as it is, negated
  inside ``Abs``, or among other terms of a sum);
- ``drop``: each additive term of an update law, one at a time, and, for a multi-input law (one command
  per channel), each additive term of each channel's command (one joint's robust term removed);
- ``unproject``: each projection removed (the rate without its switch, the set dropped);
- ``zero``: each design value of the loop set to 0.

An edit whose substitution matches nothing (the edited law is the law, piece for piece) is kept in the
catalogue, marked *not applied* (``Mutant.not_applied`` says why), and never run or scored: it is not
an equivalent mutant, it is no mutant at all.

Whole-law transformations (:func:`standard_mutants`, the falsification study's and the teeth tests'):

- ``adaptation sign``: every update law's rate negated (the proof's cancellation of the cross terms
  ``s_eps (theta_hat - theta)^T Y`` needs the sign);
- ``adaptation frozen``: every update law's rate zero (the cross terms stay);
- ``observer correction removed``: the observer's ``s_eps`` injection dropped (``sat(c) -> c`` in the
  observer's rates makes ``s_eps = s - eps sat(s/eps)`` vanish), so ``Z_tilde``'s cross term stays;
- design values that break a hypothesis (:func:`with_defaults`: below the weakest robust gain, a
  projection set excluding the truth; the values are the caller's).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import sympy as sp

from dzsym.errors import DzsymError, ModelError
from dzsym.model.filtered_error import sat

__all__ = ["Mutant", "mutants", "flip_adaptation_sign", "freeze_adaptation", "remove_observer_correction",
           "with_defaults", "standard_mutants"]


@dataclass(frozen=True)
class Mutant:
    """One edit of a law: its id, its operator, what it changes, and the mutated case.

    ``case`` is the rebuilt case (or the :class:`~dzsym.errors.DzsymError` the builders refused the
    edit with; the law's own case when the edit is not applied); ``defaults`` the loop parameters a
    ``zero`` edit changes; ``breaks`` what a whole-law transformation breaks in the proof;
    ``not_applied`` why the edit changed nothing (``""`` when it did).
    """

    id: str
    operator: str
    description: str
    case: object
    defaults: dict = field(default_factory=dict)
    breaks: str = ""
    not_applied: str = ""


def _terms(expr) -> tuple:
    return sp.Add.make_args(sp.sympify(expr))


def _unprojected(rate):
    """``Piecewise((r, inside), (0, True))`` -> ``r``; anything else unchanged."""
    rate = sp.sympify(rate)
    if isinstance(rate, sp.Piecewise) and len(rate.args) == 2 and rate.args[1].expr == 0:
        return rate.args[0].expr
    return None


def _tuning_errors(expr) -> dict:
    """``{s - eps sat(s/eps): s}`` for every tuning error in ``expr``."""
    found = {}
    for node in sp.preorder_traversal(sp.sympify(expr)):
        if isinstance(node, sat):
            numerator, denominator = sp.fraction(sp.together(node.args[0]))
            found[numerator - denominator * node] = numerator
    return found


def _without_tuning_error(expr):
    """``expr`` with ``s`` for each ``s_eps``. ``subs``, not ``xreplace``: sympy stores ``|s_eps|`` as
    ``Abs(eps sat(s/eps) - s)`` (the negated sum) and ``s_eps`` inside a longer sum as some of its
    terms, which only ``subs``'s matching of sums finds."""
    swapped = sp.sympify(expr)
    for tuning_error, plain in _tuning_errors(expr).items():
        swapped = swapped.subs(tuning_error, plain)
    return swapped


def _same_law(law, edited) -> bool:
    """Whether an edit left every piece of the law and its estimate sets as they were."""
    before, after = _laws(law), _laws(edited)
    return before.keys() == after.keys() and law.estimate_sets == edited.estimate_sets and all(
        sp.sympify(before[label]) == sp.sympify(after[label]) for label in before)


def _laws(law) -> dict:
    """The pieces of a law that can be edited: ``{label: expression}``."""
    if isinstance(law.command, tuple):  # a multi-input law: one command per channel
        pieces = {f"command v_{j + 1}": c for j, c in enumerate(law.command)}
    else:
        pieces = {"command": law.command}
    pieces.update({f"rate of {e}": r for e, r in law.estimates.items()})
    pieces.update({f"rate of {z}": r for z, r in law.observer.items()})
    return pieces


def _is_command(label: str) -> bool:
    return label == "command" or label.startswith("command v_")


def _with_piece(law, label, expr):
    if label == "command":
        return replace(law, command=expr)
    if label.startswith("command v_"):
        commands = list(law.command)
        commands[int(label.removeprefix("command v_")) - 1] = expr
        return replace(law, command=tuple(commands))
    for group in ("estimates", "observer"):
        rates = dict(getattr(law, group))
        for state in rates:
            if label == f"rate of {state}":
                rates[state] = expr
                return replace(law, **{group: rates})
    raise ModelError(f"the law has no piece {label!r}")


def _law_mutants(case) -> list:
    law = case.law
    edits = []  # (operator, description, law)
    pieces = _laws(law)
    for label, expr in pieces.items():
        if not _is_command(label):
            edits.append(("flip", f"{label} with the wrong sign", _with_piece(law, label, -expr)))
    for label, command in pieces.items():
        if not _is_command(label):
            continue
        terms = _terms(command)
        which = "" if label == "command" else f" of {label.removeprefix('command ')}"
        if len(terms) > 1:
            for index, term in enumerate(terms):
                flipped = sp.Add(*[-t if i == index else t for i, t in enumerate(terms)])
                edits.append(("flip", f"command term {term}{which} with the wrong sign",
                              _with_piece(law, label, flipped)))
            if label != "command":  # a multi-input law: one channel's term gone (one joint's robust gain)
                for index, term in enumerate(terms):
                    kept = sp.Add(*[t for i, t in enumerate(terms) if i != index])
                    edits.append(("drop", f"command term {term}{which} dropped", _with_piece(law, label, kept)))
    for gain in law.design:
        for label, expr in pieces.items():
            if gain in sp.sympify(expr).free_symbols:
                for factor in (sp.Rational(1, 2), sp.Integer(2)):
                    scaled = sp.sympify(expr).xreplace({gain: factor * gain})
                    edits.append(("scale", f"{gain} times {factor} in the {label}", _with_piece(law, label, scaled)))
    for label, expr in pieces.items():
        if _is_command(label):
            continue
        swapped = _without_tuning_error(expr)
        if _tuning_errors(expr):
            edits.append(("swap", f"s instead of s_eps in the {label}", _with_piece(law, label, swapped)))
        inner = _unprojected(expr) if _unprojected(expr) is not None else sp.sympify(expr)
        factors = _terms(inner)
        if len(factors) > 1:
            for index, term in enumerate(factors):
                kept = sp.Add(*[t for i, t in enumerate(factors) if i != index])
                dropped = expr.func(*[(kept, c) if e == inner else (e, c) for e, c in expr.args]) \
                    if isinstance(expr, sp.Piecewise) else kept
                edits.append(("drop", f"term {term} dropped from the {label}", _with_piece(law, label, dropped)))
    for state, rate in law.estimates.items():
        plain = _unprojected(rate)
        if plain is not None:
            sets = {k: v for k, v in law.estimate_sets.items() if k != state}
            edited = replace(_with_piece(law, f"rate of {state}", plain), estimate_sets=sets)
            edits.append(("unproject", f"the projection of {state} removed", edited))
    found = []
    for index, (operator, description, mutated) in enumerate(edits):
        if _same_law(law, mutated):
            found.append(Mutant(f"{operator}-{index + 1}", operator, description, case, not_applied=(
                "the edit matches nothing: every piece of the law is the same expression after it")))
            continue
        try:
            rebuilt = case.rebuild(mutated)
        except DzsymError as error:  # a mutant the builders refuse: report it, never crash the harness
            rebuilt = error
        found.append(Mutant(f"{operator}-{index + 1}", operator, description, rebuilt))
    return found


def mutants(case) -> list:
    """Every mutant of the catalogue (see the module notes) for a case with a law and a rebuild."""
    if case.law is None or case.rebuild is None or case.loop is None:
        raise ModelError(f"case {case.name!r} declares no law to mutate: give its Case law=... and rebuild=... "
                         "(dzsym.declare makes both; see docs/examples/first_order.py)")
    found = _law_mutants(case)
    for parameter in case.law.design:
        if parameter in case.loop.defaults and float(case.loop.defaults[parameter]) != 0.0:
            found.append(Mutant(f"zero-{len(found) + 1}", "zero", f"design value {parameter} = 0", case,
                                defaults={str(parameter): 0.0}))
    return found



# -- whole-law transformations ------------------------------------------------------------------


def _with_rhs(case, label, rates: dict, **loop_changes):
    loop = case.require_loop("mutated")
    rhs = tuple(rates.get(str(state), rate) for state, rate in zip(loop.states, loop.rhs))
    laws = {role: {k: rates.get(k, v) for k, v in part.items()} for role, part in loop.laws.items()}
    new_loop = replace(loop, rhs=rhs, laws=laws, name=f"{loop.name}_{label.replace(' ', '_')}", **loop_changes)
    # The mutant's loop is no longer the derivations' (the loader's agreement check would refuse it):
    # a mutant carries no derivations, only the loop and the properties to test on it.
    return replace(case, name=f"{case.name}~{label.replace(' ', '-')}", loop=new_loop, derivations=(), studies=())


def _whole_law(case, label: str, breaks: str, edit) -> Mutant:
    """``edit(group, {state: rate}) -> {state: rate}`` applied to the law's update laws (``group`` is
    ``"estimates"`` or ``"observer"``) and rebuilt, or to the loop's rates for a case without a law."""
    if case.law is not None and case.rebuild is not None:
        law = case.law
        edited = replace(law, estimates=edit("estimates", dict(law.estimates)),
                         observer=edit("observer", dict(law.observer)))
        rebuilt = case.rebuild(edited)
        return Mutant(label, "whole law", breaks, replace(rebuilt, name=f"{case.name}~{label.replace(' ', '-')}"),
                      breaks=breaks)
    loop = case.require_loop("mutated")
    groups = {"estimates": "adaptation", "observer": "observer"}
    rates = {}
    for group, role in groups.items():
        current = {name: loop.rhs[loop.state_index(name)] for name in loop.laws.get(role) or {}}
        rates.update({str(k): v for k, v in edit(group, current).items()})
    return Mutant(label, "whole law", breaks, _with_rhs(case, label, rates), breaks=breaks)


def flip_adaptation_sign(case) -> Mutant:
    """Every estimate's rate negated."""
    return _whole_law(case, "adaptation sign", "the sign of the update laws that cancels the cross terms of V'",
                      lambda group, rates: {k: -v for k, v in rates.items()} if group == "estimates" else rates)


def freeze_adaptation(case) -> Mutant:
    """Every estimate's rate zero."""
    return _whole_law(case, "adaptation frozen", "the update laws that cancel the cross terms of V'",
                      lambda group, rates: dict.fromkeys(rates, sp.S.Zero) if group == "estimates" else rates)


def remove_observer_correction(case) -> Mutant:
    """The observer's ``s_eps`` injection dropped (``sat(c) -> c``, so ``s_eps -> 0`` in its rates)."""
    def uncorrected(group, rates):
        if group != "observer":
            return rates
        if not rates:
            raise ModelError(f"case {case.name!r} has no observer to remove the correction of")
        out = {}
        for name, rate in rates.items():
            out[name] = sp.sympify(rate).replace(lambda e: isinstance(e, sat), lambda e: e.args[0])
            if out[name] == rate:
                raise ModelError(f"the observer rate of {name} in {case.name!r} has no s_eps correction to remove")
        return out

    return _whole_law(case, "observer correction removed",
                      "the observer's s_eps injection that cancels Z_tilde's cross term", uncorrected)


def with_defaults(case, label: str, breaks: str, **values) -> Mutant:
    """The case with some design values changed (``k_star=0, epsilon=0.01``)."""
    loop = case.require_loop("mutated")
    by_name = {str(p): p for p in loop.parameters}
    unknown = sorted(set(values) - set(by_name))
    if unknown:
        raise ModelError(f"case {case.name!r} has no parameters {unknown}")
    defaults = {**loop.defaults, **{by_name[k]: float(v) for k, v in values.items()}}
    new_loop = replace(loop, defaults=defaults, name=f"{loop.name}_{label.replace(' ', '_')}")
    return Mutant(label, "design values", breaks, replace(case, name=f"{case.name}~{label.replace(' ', '-')}",
                                                          loop=new_loop), breaks=breaks)


def standard_mutants(case, *, design=()) -> list:
    """The mutations that apply to ``case``: adaptation sign and frozen, the observer correction when it
    has an observer, and each ``(label, breaks, values)`` of ``design`` (design values that break a
    condition of the proof: below the weakest robust gain, a set that excludes the truth)."""
    loop = case.require_loop("mutated")
    out = [flip_adaptation_sign(case), freeze_adaptation(case)]
    if loop.laws.get("observer"):
        out.append(remove_observer_correction(case))
    out += [with_defaults(case, label, breaks, **values) for label, breaks, values in design]
    return out
