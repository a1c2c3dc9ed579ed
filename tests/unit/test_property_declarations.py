"""A case's rate inequality (``Case.dissipation``) and the terms of V the level sets read."""

from __future__ import annotations

from dataclasses import replace

import pytest

from dzsym import Dissipation
from dzsym.errors import DerivationError, ModelError
from dzsym.load import load_case
from dzsym.testing.properties import HOLDS, INCONCLUSIVE, VIOLATED, combine_outcomes, lyapunov_terms


def test_the_terms_of_v_are_read_from_the_loop():
    labels = [t.label for t in lyapunov_terms(load_case("wang2004").loop)]
    assert sorted(labels) == ["phihat", "s_eps", "thetahat_1", "thetahat_2", "thetahat_3"]
    labels = [t.label for t in lyapunov_terms(load_case("jasim_t2").loop)]
    assert {"s_eps", "Ztilde_1", "Ztilde_2", "betahat", "Phihat"} <= set(labels)


def test_a_term_that_is_not_a_positive_square_is_refused():
    loop = load_case("wang2004").loop
    x_1 = loop.states[0]
    broken = replace(loop, outputs={**loop.outputs, "V": loop.outputs["V"] - x_1**2})
    with pytest.raises(ModelError, match="neither a positive multiple of a square nor c \\* \\(an expression shown >= 0"):
        lyapunov_terms(broken)


def test_claimed_properties_need_the_rate_inequality():
    case = load_case("wang2004")
    with pytest.raises(DerivationError, match="declare dissipation"):
        replace(case, dissipation=None)
    with pytest.raises(DerivationError, match="neither loop parameters, property_values nor loop outputs"):
        replace(case, dissipation=Dissipation(rates=(("k_d", "s_epsilon"),), claim="W1"))
    with pytest.raises(DerivationError, match="supply term"):
        replace(case, dissipation=Dissipation(rates=(("k_d", "s_eps"),), supply=("k_d", "d_over_m"), claim="W1"))
    with pytest.raises(DerivationError, match="pairs"):
        Dissipation(rates=("k_d",), claim="W1")


def test_outcomes_combine_to_the_worst():
    assert combine_outcomes([HOLDS, HOLDS]) == HOLDS
    assert combine_outcomes([HOLDS, INCONCLUSIVE]) == INCONCLUSIVE
    assert combine_outcomes([INCONCLUSIVE, VIOLATED, HOLDS]) == VIOLATED
