"""The claimed rate read at every sample: exact up to rounding on the laws, and it catches the gaps.

Issue 17 found that ``V`` nonincreasing lets through a halved gain, ``2 Gamma`` in an update, the
observer correction dropped and a flipped ``beta_hat`` sign. ``rate`` reads the claim itself,
``V'(t, x(t)) <= -k_d s_eps^2``, with ``V'`` by the chain rule through the loop, at every sample of
an edge draw (:func:`dzsym.testing.strategies.edge_draws`); each mutant below must be ``violated``
by more than the rounding bound, and the unedited law must hold. (The dropped observer correction
of theorem 1 is not among them: the LuGre observer error decays at a rate ``sigma_0 |qdot| / g``
so fast that its cross term in ``V'`` never outweighs the claim's slack along a run; the proof
kills it, docs/MUTATION.md.)
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
import sympy as sp

from dzsym.load import load_case
from dzsym.mutate import mutants
from dzsym.simulate.integrate import simulate
from dzsym.testing.properties import VIOLATED, check_draw
from dzsym.testing.rate import UNIT_ROUNDOFF, magnitude, rate_along_run
from dzsym.testing.strategies import edge_draws

pytestmark = [pytest.mark.property, pytest.mark.simulation]


@functools.cache
def case(name):
    return load_case(name)


def mutant(name, description):
    return next(m for m in mutants(case(name)) if m.description == description).case


def rate_outcome(law, draw, t_final):
    found = check_draw(law, parameters=draw.parameters, initial_state=draw.initial_state, t_final=t_final,
                       properties=["rate"], pair=False)
    return found.results["rate"]


@pytest.mark.parametrize("name", ["wang2004", "sato2005", "jasim_t1", "jasim_t2"])
def test_the_laws_hold_the_rate_on_their_edge_draws(name):
    law = case(name)
    for draw in edge_draws(law):
        result = rate_outcome(law, draw, min(law.horizons.check, 1.0))
        assert result.holds, str(result)


@pytest.mark.parametrize(("name", "description"), [
    ("wang2004", "k_d times 1/2 in the command"),                    # the halved gain, -k_d s/2
    ("jasim_t1", "Gamma_2 times 2 in the rate of Psihat_2"),          # 2 Gamma in an update
    ("jasim_t2", "rate of betahat with the wrong sign"),              # the flipped beta_hat
])
def test_the_gaps_of_issue_17_are_violated_beyond_rounding(name, description):
    edited = mutant(name, description)
    found = [rate_outcome(edited, draw, case(name).horizons.check) for draw in edge_draws(case(name))]
    worst = min(found, key=lambda r: r.margin)
    assert worst.outcome == VIOLATED, [str(r) for r in found]
    # Far outside rounding (about 1e-13 of |V'| here): the deficit is a cross term of the edit.
    assert -worst.margin > 1e-8 * worst.scale, str(worst)


def test_the_rounding_bound_covers_the_float64_error_of_v_rate():
    """``n u M`` against V' evaluated symbolically at 40 digits, at samples of a run of law W."""
    law = case("wang2004")
    loop = law.loop
    run = simulate(loop, t_final=0.2, dt=1e-3, compiled=False)
    along = rate_along_run(loop, run)
    V = loop.outputs["V"]
    exact = sp.diff(V, loop.time) + sum(sp.diff(V, s) * f for s, f in zip(loop.states, loop.rhs))
    values = {p: sp.Float(run.parameters[str(p)], 40) for p in loop.parameters}
    for k in range(0, run.t.size, 40):
        point = {loop.time: sp.Float(run.t[k], 40), **{s: sp.Float(run[str(s)][k], 40) for s in loop.states}, **values}
        reference = float(exact.evalf(40, subs=point))
        assert abs(along.rate[k] - reference) <= along.rounding[k], (k, along.rate[k], reference, along.rounding[k])
    assert along.operations > 0 and np.all(along.rounding >= 0)
    assert np.max(along.rounding) < 1e3 * UNIT_ROUNDOFF * np.max(np.abs(along.rate)) * along.operations


def test_magnitude_sums_the_sizes_of_the_terms():
    x, y = sp.symbols("x y", real=True)
    assert magnitude(x - 2 * y) == sp.Abs(x) + 2 * sp.Abs(y)
    assert magnitude((x - y) ** 2) == (sp.Abs(x) + sp.Abs(y)) ** 2
    assert magnitude(sp.sin(x) - 3) == sp.Abs(sp.sin(x)) + 3
