"""Mutant laws: a case's closed loop transformed so that a hypothesis of its proof fails.

Each mutant is built from the case's own loop (``dataclasses.replace`` of its right-hand side,
projection or defaults), never by retyping a law, so it applies to any case with the structure it
needs. The falsification study (``docs/FALSIFICATION.md``, :mod:`dzsym.sweep.falsification`)
counts the simulations each search needs to find the violation; the property tests' teeth check
that the properties catch them.

Mutations
---------
- ``adaptation sign``: every update law's rate negated (the proof's cancellation of the cross terms
  ``s_eps (theta_hat - theta)^T Y`` needs the sign).
- ``adaptation frozen``: every update law's rate zero (the cross terms stay).
- ``robust gain``: the design values below the weakest condition (``k* + k_d eps < max(b_r, -b_l)``,
  dzsym's weakest-condition finding), or for an adaptive robust gain a projection set excluding its
  true value; the values are the caller's (:func:`with_defaults`).
- ``set excludes the truth``: a projection set whose upper edge is below the true value
  (``Phi_max < Phi``), the hypothesis ``Phi_max >= Phi`` of theorems 1 and 2 broken (values from
  the caller). Removing the projection altogether is not a mutant of the Lyapunov claim: the
  unprojected update laws satisfy the same ``V'`` bound, and the property it breaks, ``in_sets``, is
  measured against the sets the loop clips to, which a loop without projection does not have.
- ``observer correction removed``: the observer's ``s_eps`` injection dropped (``sat(c) -> c`` in the
  observer's rates makes ``s_eps = s - eps sat(s/eps)`` vanish), so ``Z_tilde``'s cross term stays.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import sympy as sp

from dzsym.errors import ModelError
from dzsym.model.filtered_error import sat

__all__ = ["Mutant", "flip_adaptation_sign", "freeze_adaptation", "remove_observer_correction",
           "with_defaults", "standard_mutants"]


@dataclass(frozen=True)
class Mutant:
    """A transformed case and what it breaks."""

    name: str
    breaks: str
    case: object


def _with_rhs(case, label, rates: dict, **loop_changes):
    loop = case.require_loop("mutated")
    rhs = tuple(rates.get(str(state), rate) for state, rate in zip(loop.states, loop.rhs))
    laws = {role: {k: rates.get(k, v) for k, v in part.items()} for role, part in loop.laws.items()}
    new_loop = replace(loop, rhs=rhs, laws=laws, name=f"{loop.name}_{label.replace(' ', '_')}", **loop_changes)
    # The mutant's loop is no longer the derivations' (the loader's agreement check would refuse it):
    # a mutant carries no derivations, only the loop and the properties to test on it.
    return replace(case, name=f"{case.name}~{label.replace(' ', '-')}", loop=new_loop, derivations=(), studies=())


def _adaptation(case):
    loop = case.require_loop("mutated")
    return {name: loop.rhs[loop.state_index(name)] for name in loop.laws["adaptation"]}


def flip_adaptation_sign(case) -> Mutant:
    """Every estimate's rate negated."""
    rates = {k: -v for k, v in _adaptation(case).items()}
    return Mutant("adaptation sign", "the sign of the update laws that cancels the cross terms of V'",
                  _with_rhs(case, "adaptation sign", rates))


def freeze_adaptation(case) -> Mutant:
    """Every estimate's rate zero."""
    rates = {k: sp.S.Zero for k in _adaptation(case)}
    return Mutant("adaptation frozen", "the update laws that cancel the cross terms of V'",
                  _with_rhs(case, "adaptation frozen", rates))


def remove_observer_correction(case) -> Mutant:
    """The observer's ``s_eps`` injection dropped (``sat(c) -> c``, so ``s_eps -> 0`` in its rates)."""
    loop = case.require_loop("mutated")
    observers = list(loop.laws.get("observer", {}))
    if not observers:
        raise ModelError(f"case {case.name!r} has no observer to remove the correction of")
    rates = {}
    for name in observers:
        rate = loop.rhs[loop.state_index(name)]
        corrected = rate.replace(lambda e: isinstance(e, sat), lambda e: e.args[0])
        if corrected == rate:
            raise ModelError(f"the observer rate of {name} in {case.name!r} has no s_eps correction to remove")
        rates[name] = corrected
    return Mutant("observer correction removed", "the observer's s_eps injection that cancels Z_tilde's cross term",
                  _with_rhs(case, "observer correction removed", rates))


def with_defaults(case, label: str, breaks: str, **values) -> Mutant:
    """The case with some design values changed (``k_star=0, epsilon=0.01``)."""
    loop = case.require_loop("mutated")
    by_name = {str(p): p for p in loop.parameters}
    unknown = sorted(set(values) - set(by_name))
    if unknown:
        raise ModelError(f"case {case.name!r} has no parameters {unknown}")
    defaults = {**loop.defaults, **{by_name[k]: float(v) for k, v in values.items()}}
    new_loop = replace(loop, defaults=defaults, name=f"{loop.name}_{label.replace(' ', '_')}")
    return Mutant(label, breaks, replace(case, name=f"{case.name}~{label.replace(' ', '-')}", loop=new_loop))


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
