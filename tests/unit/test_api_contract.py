"""The API's contract: a malformed declaration raises a DzsymError naming the field, at construction.

Never an AttributeError or TypeError from deep inside sympy, never accepted silently: a ``nan`` bound or
a ``zoo`` rate would otherwise reach the provers and come back as a "finding", and a case name would
become a path outside the output folder.
"""

from __future__ import annotations

import math

import pytest
import sympy as sp

from dzsym import Assumption, Case, Claim, Derivation
from dzsym.errors import DerivationError, DzsymError
from dzsym.files import require_safe_name
from dzsym.load import load_case

x = sp.Symbol("x", real=True)
k = sp.Symbol("k", positive=True)


def _derivation(**changes):
    fields = dict(name="d", title="d", source="d", dynamics={x: -k * x}, lyapunov=x**2 / 2, design=(k,),
                  claims=(Claim("X1", -k * x**2),))
    fields.update(changes)
    return Derivation(**fields)


@pytest.mark.parametrize("make, field", [
    (lambda: Claim("X", float("nan")), "bound"),
    (lambda: Claim("X", sp.nan), "bound"),
    (lambda: Claim("X", sp.zoo * x), "bound"),
    (lambda: Claim("X", -sp.oo), "bound"),
    (lambda: Claim("X", -x**2, lhs=sp.nan), "lhs"),
    (lambda: Claim(None, -x**2), "claim id=None"),
    (lambda: Claim("", -x**2), "claim id=''"),
    (lambda: Claim("X", -x**2, without="bounded"), "without"),
    (lambda: Claim("X", -x**2, extra=(x <= 1,)), "extra"),
    (lambda: Assumption("a", sp.Le(x + sp.zoo, 1, evaluate=False)), "hypothesis 'a'"),
    (lambda: Assumption(None, x <= 1), "hypothesis name=None"),
    (lambda: _derivation(lyapunov=None), "lyapunov=None"),
    (lambda: _derivation(dynamics=None), "dynamics=None"),
    (lambda: _derivation(dynamics={}), "dynamics={}"),
    (lambda: _derivation(dynamics={x: sp.nan}), "rate of x"),
    (lambda: _derivation(dynamics={x: -k * x + sp.zoo}), "rate of x"),
    (lambda: _derivation(lyapunov=x**2 + sp.nan), "Lyapunov candidate"),
    (lambda: _derivation(claims="X1"), "claims='X1'"),
    (lambda: _derivation(claims=None), "claims=None"),
    (lambda: _derivation(claims=(x <= 0,)), "claims holds"),
    (lambda: _derivation(hypotheses=(Claim("H", -x**2),)), "a Claim goes in claims="),
    (lambda: _derivation(signals="d"), "signals='d'"),
    (lambda: _derivation(design=(1,)), "design holds 1"),
    (lambda: _derivation(name=None), "derivation name=None"),
    (lambda: Case(name="c", title="c", source="c", derivations=None), "derivations=None"),
    (lambda: Case(name="c", title="c", source="c", derivations=_derivation()), "must be a tuple"),
    (lambda: Case(name="../../x", title="c", source="c", derivations=(_derivation(),)), "'../../x'"),
    (lambda: Case(name="a/b", title="c", source="c", derivations=(_derivation(),)), "'a/b'"),
    (lambda: Case(name="..", title="c", source="c", derivations=(_derivation(),)), "'..'"),
    (lambda: Case(name="x" * 300, title="c", source="c", derivations=(_derivation(),)), "300 characters"),
    (lambda: Case(name=None, title="c", source="c", derivations=(_derivation(),)), "case name=None"),
    (lambda: Case(name="c", title="c", source="c", derivations=(_derivation(),), state_box=None), "state_box=None"),
], ids=lambda v: v if isinstance(v, str) else "")
def test_a_malformed_declaration_is_a_dzsym_error_naming_the_field(make, field):
    with pytest.raises(DzsymError) as raised:
        make()
    assert isinstance(raised.value, DerivationError)
    assert field in str(raised.value), str(raised.value)


def test_an_inverted_or_infinite_state_box_is_refused():
    case = load_case("wang2004")
    from dataclasses import replace

    with pytest.raises(DerivationError, match=r"state_box\['x_1'\]=\(1, -1\) is inverted"):
        replace(case, state_box={**case.state_box, "x_1": (1, -1)})
    with pytest.raises(DerivationError, match=r"state_box\['x_1'\].*two finite numbers"):
        replace(case, state_box={**case.state_box, "x_1": (0, math.inf)})
    with pytest.raises(DerivationError, match=r"estimate_box=\(0.9, 0.1\) is inverted"):
        replace(case, estimate_box=(0.9, 0.1))
    assert replace(case, state_box={**case.state_box, "x_1": (0.5, 0.5)}).state_box["x_1"] == (0.5, 0.5)


@pytest.mark.parametrize("name", ["wang2004", "jasim_t1", "my law (v2)", "theorem-1~flip", "é" * 100])
def test_plain_names_are_safe(name):
    assert require_safe_name("case name", name) == name


@pytest.mark.parametrize("name", ["", " ", ".hidden", "..", "a/b", "a\\b", "a\nb", "a\0b", "x" * 101, "é" * 101])
def test_names_that_could_leave_a_folder_are_refused(name):
    with pytest.raises(ValueError):
        require_safe_name("case name", name)
