"""Changes of variables without a solver: the invertibility check, the inverse, the back-mapping of a
point, the search for a combination and the raw-coordinate restatement of a filtered-error derivation."""

from __future__ import annotations

from fractions import Fraction

import pytest
import sympy as sp

from dzsym import sat
from dzsym.derive.coordinates import change_of_variables, in_error_coordinates, representative_value
from dzsym.derive.derivation import Assumption, Claim, Derivation
from dzsym.errors import DerivationError
from dzsym.prove.coordinates import claim_frame, find_change_of_variables, linear_combinations

x1, x2, x3, d = sp.symbols("x1 x2 x3 d", real=True)
lam, k, eps = sp.symbols("lambda k epsilon", positive=True)
sigma = sp.Symbol("sigma", real=True)
FILTERED = lam**2 * x1 + 2 * lam * x2 + x3


def test_the_filtered_error_replaces_the_last_coordinate_with_determinant_one():
    change = change_of_variables({sigma: FILTERED}, (x1, x2, x3))
    assert change.replaced == (x3,)
    assert change.determinant == 1
    assert change.inverse == {x3: sigma - lam**2 * x1 - 2 * lam * x2}
    assert change.apply(FILTERED) == sigma
    assert change.apply(sat(FILTERED / eps)) == sat(sigma / eps)


def test_a_scaled_coordinate_has_its_scale_as_determinant():
    change = change_of_variables({sigma: lam * x1}, (x1,))
    assert change.determinant == lam and change.inverse == {x1: sigma / lam}


def test_two_coordinates_are_checked_together():
    a, b = sp.symbols("a b", real=True)
    change = change_of_variables({a: x1 + x2, b: x1 - x2}, (x1, x2))
    assert set(change.replaced) == {x1, x2}
    assert sp.simplify(change.apply(x1 + x2) - a) == 0 and sp.simplify(change.apply(x1 - x2) - b) == 0
    assert change.determinant != 0


@pytest.mark.parametrize("definitions, words", [
    ({sp.Symbol("a", real=True): x1 + x2, sp.Symbol("b", real=True): 2 * x1 + 2 * x2}, "invertibl"),
    ({sigma: d * x1}, "provably nonzero"),  # d may be zero: not invertible everywhere
    ({sigma: x1**2 + x2**2}, "affine"),
    ({sp.Symbol("sigma", positive=True): x1 + x2}, "no sign assumption"),
    ({x1: x1 + x2}, "name of its own"),
    ({sigma: lam + k}, "no real variable"),
])
def test_a_map_that_is_not_a_proof_coordinate_is_one_clear_error(definitions, words):
    with pytest.raises(DerivationError) as error:
        change_of_variables(definitions, (x1, x2, d, lam, k), field="coordinates")
    message = str(error.value)
    assert "\n" not in message and message.startswith("coordinates={") and words in message
    assert str(next(iter(definitions.values()))) in message


def _scalar(**extra):
    s = lam * x1 + x2  # n = 2
    return Derivation(name="chain", title="t", source="s", dynamics={x1: x2, x2: -k * s + d - lam * x2},
                      lyapunov=s**2 / 2 + x1**2, signals=(d,), design=(k, lam),
                      claims=(Claim("C", -k * s**2),), **extra)


def test_a_derivation_declares_its_proof_coordinates_checked_invertible():
    change = _scalar(coordinates={sigma: lam * x1 + x2}).change_of_coordinates()
    assert change.replaced == (x2,) and change.origin == "declared"
    assert _scalar().change_of_coordinates() is None


@pytest.mark.parametrize("coordinates, words", [
    ({sigma: x1 + x1}, None),  # fine: one variable
    ({sigma: d * x1}, "not provably nonzero"),
    ({sigma: x1 + sp.Symbol("y", real=True)}, "undeclared"),
    ([(sigma, x1)], "must be a dict"),
])
def test_bad_declared_coordinates_name_the_field_and_value(coordinates, words):
    if words is None:
        assert _scalar(coordinates=coordinates).change_of_coordinates().replaced == (x1,)
        return
    with pytest.raises(DerivationError) as error:
        _scalar(coordinates=coordinates)
    message = str(error.value)
    assert "\n" not in message and "coordinates" in message and words in message


def test_a_point_in_new_coordinates_maps_back_exactly():
    change = change_of_variables({sigma: FILTERED}, (x1, x2, x3))
    point = change.to_original({sigma: Fraction(3), x1: Fraction(1), lam: Fraction(2)}, symbols=(x1, x2, x3, lam))
    # x2 was left free (the claim no longer depends on it): it takes 0; x3 = 3 - 4*1 - 0.
    assert point == {x1: 1, x2: 0, x3: -1, lam: 2}
    assert FILTERED.xreplace({s: sp.Rational(v.numerator, v.denominator) for s, v in point.items()}) == 3
    # A free parameter takes a value its assumptions allow.
    assert change.to_original({sigma: Fraction(1, 2)}, symbols=(x1, x2, x3, lam))[lam] == 1
    # Outside the assumptions (lam = 0 makes the inverse undefined) the replaced variable is left out.
    scaled = change_of_variables({sigma: lam * x1}, (x1,))
    assert x1 not in scaled.to_original({sigma: Fraction(1), lam: Fraction(0)})


def test_representative_values_respect_sign_assumptions():
    assert representative_value(sp.Symbol("p", positive=True)) == 1
    assert representative_value(sp.Symbol("q", negative=True)) == -1
    assert representative_value(sp.Symbol("r", nonpositive=True)) == 0
    assert representative_value(sp.Symbol("z", real=True)) == 0


def test_the_search_finds_a_combination_that_appears_throughout():
    residual = -k * FILTERED**2 + d * sat(FILTERED / eps) - sp.Abs(FILTERED) * eps
    relations = [sp.Abs(d) <= eps * sp.Abs(lam**2 * x1 + 2 * lam * x2 + x3)]
    (combination, pivot), *_ = linear_combinations(residual, *relations)
    assert combination == FILTERED and pivot == x3
    change = find_change_of_variables(residual, relations)
    assert change.origin.startswith("found") and change.replaced == (x3,)
    frame = claim_frame(residual, relations, relations)
    assert frame.symbols == {k, d, eps, frame.change.new[0]}
    assert frame.original_residual == residual and frame.original_relations == tuple(relations)


def test_combinations_that_pay_only_once_another_is_a_coordinate_or_together():
    y, f = sp.symbols("y f", real=True)
    # alpha-like: s alone leaves x1, x2 in the second combination; after it, s pays too.
    second = f + lam * x2 + x3 - y
    residual, relation = -k * FILTERED**2 + sp.Abs(second) * sp.Abs(FILTERED), sp.Abs(second) <= 1
    change = find_change_of_variables(residual, [relation])
    assert len(change.new) == 2 and change.apply(residual).free_symbols == {k, *change.new}
    assert change.apply_relation(relation).free_symbols <= set(change.new)
    # Neither alone removes a variable; together they leave two coordinates.
    a, b = x1 + x2 + x3, x3 + y
    change = find_change_of_variables(-a**2 + sp.Abs(a) * sp.Abs(b))
    assert len(change.new) == 2 and change.apply(-a**2 + sp.Abs(a) * sp.Abs(b)).free_symbols == set(change.new)


def test_no_change_where_the_variables_appear_on_their_own():
    assert find_change_of_variables(x1 * x2 + sp.Abs(x1 + x2)) is None  # x1 stays: nothing gained
    assert find_change_of_variables(-x1**2 + sp.Abs(x1)) is None  # one variable: nothing to combine
    frame = claim_frame(-x1**2, [], [], find=True)
    assert frame.change is None and frame.original_point({x1: Fraction(1)}) == {x1: 1}


def test_raw_error_coordinates_give_back_the_derivation_in_s():
    s, th = sp.symbols("s thetahat", real=True)
    rate_s = -k * s - eps * sat(s / eps) + d
    in_s = Derivation(name="toy", title="t", source="s", dynamics={s: rate_s, th: s * d},
                      lyapunov=s**2 / 2 + th**2 / 2, signals=(d,), design=(k, eps),
                      hypotheses=(Assumption("bound", sp.Abs(d) <= eps * sp.Abs(s) + 1),),
                      claims=(Claim("C", -k * s**2 + s * d + th * s * d + sp.Abs(s)),))
    raw = in_error_coordinates(in_s, s, (x1, x2, x3), lam)
    assert raw.states == (x1, x2, x3, th) and lam in raw.design and s not in raw.declared
    assert raw.dynamics[x1] == x2 and raw.dynamics[x2] == x3
    change = change_of_variables({s: FILTERED}, raw.states)  # s itself as the new coordinate
    assert sp.expand(change.apply(raw.residual(raw.claims[0])) - in_s.residual(in_s.claims[0])) == 0
    assert change.apply_relation(raw.hypotheses[0].relation) == in_s.hypotheses[0].relation


@pytest.mark.parametrize("arguments, words", [
    (dict(s=x1, x_tilde=(x2, x3)), "is not a state"),
    (dict(x_tilde=(x1,)), "at least two"),
    (dict(x_tilde=(x1, d)), "fresh real Symbol"),
])
def test_bad_raw_coordinates_are_one_clear_error(arguments, words):
    s = sp.Symbol("s", real=True)
    in_s = Derivation(name="toy", title="t", source="s", dynamics={s: -k * s + d}, lyapunov=s**2 / 2,
                      signals=(d,), design=(k,), claims=(Claim("C", -k * s**2 + s * d),))
    arguments = {"s": s, **arguments}
    with pytest.raises(DerivationError, match=words):
        in_error_coordinates(in_s, arguments["s"], arguments["x_tilde"], lam)
