"""Teeth: where a hypothesis of a theorem is broken, the property checks must report a violation.

These are not ``xfail``: each asserts that the checker finds the violation beyond its numerical
error (outcome ``violated``, from adaptive runs at two tolerances), so a checker that cannot fail would
fail here. The mutants are the case's own loop transformed (:mod:`dzsym.testing.mutants`);
docs/FALSIFICATION.md measures how many simulations each search needs to find them.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from dzsym.load import load_case
from dzsym.simulate.integrate import simulate
from dzsym.sweep.search import DrawSpace
from dzsym.testing.mutants import (
    flip_adaptation_sign,
    freeze_adaptation,
    remove_observer_correction,
    with_defaults,
)
from dzsym.testing.properties import VIOLATED, check_draw, check_run

pytestmark = [pytest.mark.property, pytest.mark.simulation]


@functools.cache
def case(name):
    return load_case(name)


def violated(law, **options):
    found = check_draw(law, **options)
    return {k for k, r in found.results.items() if r.outcome == VIOLATED}, found


@pytest.mark.parametrize("name", ["jasim_t1", "jasim_t2"])
def test_projection_set_excluding_the_true_phi_breaks_the_integrated_claim(name):
    """Phi_max = 0.3 < Phi = 1/m = 1: the projection stops Phi_hat short of the truth and V rises."""
    law = case(name)
    broken, found = violated(law, t_final=2.0, parameters={"Phi_max": 0.3}, initial_state={"Phihat": 0.2},
                             properties=[*law.properties, "dissipation_windows"])
    # V rises and falls back: the windowed form catches it, V(t) <= V(0) does not on this draw.
    assert "dissipation_windows" in broken, [str(r) for r in found.results.values()]
    windows = found.results["dissipation_windows"]
    assert -windows.margin > 100 * windows.tolerance, str(windows)
    # Projection itself stays exact even with a wrong set.
    assert found.results["in_sets"].holds
    assert found.run["Phihat"].max() <= 0.3


def test_theorem_2_with_psi_sets_tighter_than_the_papers_breaks_the_integrated_claim():
    law = case("jasim_t2")
    broken, found = violated(law, t_final=2.0, parameters={"Psimax_1": 0.002, "Psimax_2": 0.002, "Psimax_3": 0.002},
                             properties=[*law.properties, "dissipation_windows"])
    assert broken & {"dissipation", "dissipation_windows"}, [str(r) for r in found.results.values()]


def test_law_w_with_robust_gain_below_the_weakest_condition_breaks_the_integrated_claim():
    """k* = 0 and eps = 0.01: k* + k_d eps = 0.1 < max(b_r, -b_l) = 0.7 for the widest dead zone.

    (With eps = 0.1, k_d eps = 1 alone already covers |d/m| <= 0.7, and V stays monotone even at
    k* = 0: the paper's condition k* >= rho/m_min ignores that margin.)
    """
    # k_star is declared positive: "no robust term" is the smallest positive gain, not 0.
    law = with_defaults(case("wang2004"), "robust gain", "k*", k_star=1e-9, epsilon=0.01).case
    broken, found = violated(law, t_final=1.0, parameters={"b_r": 0.6, "b_l": -0.7, "m_r": 0.85, "m_l": 0.85},
                             initial_state={"x_1": 0.0, "x_2": 2.5})
    assert found.results["bounded"].holds
    assert "dissipation" in broken, str(found.results["dissipation"])


def seed_zero_draw(law, index):
    """Draw ``index`` of the random search with seed 0 (``dzsym sweep --seed 0``), the same on every machine."""
    space = DrawSpace(law)
    rng = np.random.default_rng(0)
    for _ in range(index):
        space.random(rng)
    return space.to_draw(space.random(rng), index)


# (law, mutation, draw of seed 0): the first draw of seed 0 on which the check finds the violation at
# t_final = 1 s (the search's first hit; docs/FALSIFICATION.md measures the searches over 20 seeds).
MUTANT_DRAWS = [
    ("wang2004", flip_adaptation_sign, 0),
    ("wang2004", freeze_adaptation, 4),
    ("sato2005", flip_adaptation_sign, 0),
    ("jasim_t1", flip_adaptation_sign, 0),
    ("jasim_t1", freeze_adaptation, 10),
    ("jasim_t2", flip_adaptation_sign, 0),
    ("jasim_t2", freeze_adaptation, 4),
    ("jasim_t2", remove_observer_correction, 6),
]


@pytest.mark.parametrize(("name", "mutate", "index"), MUTANT_DRAWS,
                         ids=[f"{n}-{m.__name__}" for n, m, _ in MUTANT_DRAWS])
def test_mutant_laws_are_caught(name, mutate, index):
    law = mutate(case(name)).case
    draw = seed_zero_draw(law, index)
    broken, found = violated(law, t_final=1.0, parameters=draw.parameters, initial_state=draw.initial_state)
    assert broken & {"dissipation", "lyapunov", "bounded"}, [str(r) for r in found.results.values()]
    # The same draw of the correct law holds.
    assert all(r.holds for r in check_draw(case(name), parameters=draw.parameters, initial_state=draw.initial_state,
                                           t_final=1.0).results.values())


def test_a_nan_in_v_violates_the_level_sets():
    law = case("wang2004")
    run = simulate(law.loop, t_final=0.01, dt=law.horizons.dt, compiled=False)
    poisoned = dict(run.signals)
    poisoned["x_2"] = run["x_2"].copy()
    poisoned["x_2"][3] = float("nan")
    bad = type(run)(run.name, run.t, poisoned, run.parameters, run.dt, run.method, run.state_names,
                    run.output_names, run.metadata)
    assert check_run(law, bad, properties=["bounded"])["bounded"].outcome == VIOLATED


def test_the_windowed_claim_is_inconclusive_along_a_correct_law():
    """docs/FINDINGS.md 11: V' <= -k_d s_eps^2 holds with equality in the boundary layer, so fixed-step RK4
    across the switches shows small rises of V: within the numerical error, neither pass nor violation,
    even after one finer rerun. The claimed forms (integrated from 0) hold on the same draw."""
    law = case("wang2004")
    draw = seed_zero_draw(law, 0)
    found = check_draw(law, parameters=draw.parameters, initial_state=draw.initial_state,
                       properties=[*law.properties, "dissipation_windows"], compiled=False, method="rk4")
    windows = found.results["dissipation_windows"]
    assert windows.outcome == "inconclusive", str(windows)
    assert windows.margin < 0 and -windows.margin <= windows.tolerance
    assert found.steps == (law.horizons.dt / 2, law.horizons.dt / 4)  # the finer rerun happened
    assert all(r.holds for k, r in found.results.items() if k != "dissipation_windows")
