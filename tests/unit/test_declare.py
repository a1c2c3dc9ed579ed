"""``dzsym.declare``: a law in one call, with everything else derived and overridable.

The declaration must build exactly the case the long form spelled out (the same derivations, loop,
claims, properties, design checks), so every verdict and figure is unchanged: the tour's law is
compared with its long form kept in ``tests/unit/laws/first_order_long.py``, and each converted
bundled law with its long form as committed before the conversion (read from git).
"""

from __future__ import annotations

import dataclasses
import importlib
import subprocess
from pathlib import Path

import pytest
import sympy as sp

import dzsym
from dzsym import Assumption, Claim, DeadZone, DeadZoneBounds, Estimate, Horizons, PlantA, sat, tuning_error
from dzsym.derive.declare import DEFAULT_HORIZONS, describe
from dzsym.errors import DerivationError
from dzsym.load import load_case

ROOT = Path(__file__).resolve().parents[2]
LONG_FORM = Path(__file__).resolve().parent / "laws" / "first_order_long.py"
#: The last commit with each bundled law in the long form.
BEFORE = {"wang2004": "69003dc", "sato2005": "69003dc", "jasim_t1": "7642203", "jasim_t2": "7642203"}


def assert_same_case(old, new, *, class_b=False):
    """Every field equal; the callables compared by what they give (design checks, a rebuild of the law).

    ``class_b``: one difference the declaration makes, read by no stage: the derivations' ``design``
    symbols are the same set in another order (``Derivation.declared`` is a set, and the order of the
    long form's tuple, ``w`` among the gains, follows no rule a declaration could state).
    """
    for item in dataclasses.fields(old):
        if item.name in ("rebuild", "declaration", "origin"):
            continue
        if item.name == "parameter_ranges":  # newer than the long forms (the monitor's box, from the example)
            continue
        a, b = getattr(old, item.name), getattr(new, item.name)
        if item.name == "design_conditions":
            a, b = [str(r) for r in a()], [str(r) for r in b()]
        if item.name == "benchmark" and a is not None:  # the long form read from a copy elsewhere: its file's name
            a, b = dataclasses.replace(a, reference_c=Path(a.reference_c).name), \
                dataclasses.replace(b, reference_c=Path(b.reference_c).name)
        if class_b and item.name == "derivations":
            assert [set(d.design) for d in a] == [set(d.design) for d in b]
            a, b = [_but_design(d) for d in a], [_but_design(d) for d in b]
        assert a == b, f"field {item.name} differs"
    rebuilt_old, rebuilt_new = old.rebuild(old.law), new.rebuild(new.law)
    assert [_but_design(d) for d in rebuilt_old.derivations] == [_but_design(d) for d in rebuilt_new.derivations]
    assert [set(d.design) for d in rebuilt_old.derivations] == [set(d.design) for d in rebuilt_new.derivations]
    assert rebuilt_old.loop == rebuilt_new.loop


def _but_design(derivation) -> dict:
    return {item.name: getattr(derivation, item.name) for item in dataclasses.fields(derivation) if item.name != "design"}


def test_the_tour_law_declared_is_its_long_form():
    old = load_case(str(LONG_FORM))  # the long form still loads, agreement check and all
    new = load_case(str(ROOT / "docs" / "examples" / "first_order.py"))
    assert_same_case(old, new)
    assert old.declaration is None and new.declaration is not None  # the long form still loads, as it was


@pytest.mark.parametrize("name", ["wang2004", "sato2005", "jasim_t1", "jasim_t2"])
def test_a_bundled_law_declared_is_its_long_form(tmp_path, monkeypatch, name):
    package = tmp_path / "long_form"
    package.mkdir()
    (package / "__init__.py").write_text("", encoding="utf-8")
    for module in ("wang2004", "sato2005", "jasim_t1", "jasim_t2"):  # jasim_t2 imports jasim_t1 beside it
        try:
            text = subprocess.run(["git", "show", f"{BEFORE[module]}:derivations/{module}.py"], cwd=ROOT,
                                  capture_output=True, text=True, check=True, timeout=60).stdout
        except (OSError, subprocess.CalledProcessError, subprocess.TimeoutExpired):
            pytest.skip(f"no git history with the long form of {module} (commit {BEFORE[module]})")
        (package / f"{module}.py").write_text(text, encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    old = importlib.import_module(f"long_form.{name}").CASE
    assert_same_case(old, load_case(name), class_b=name.startswith("jasim"))


# -- a law with every field defaulted, and with every field given --------------------------------------

t, x, a = sp.symbols("t x a", real=True)
b = sp.Symbol("b", positive=True)
PLANT = PlantA("scalar", states=(x,), coefficients=(a,), regressors=(-x,), gain=b, time=t)
s, u_fd, (Y,), d = dzsym.signals_of(PLANT)
k_d, gamma, eta, eps, k_star, lam, other = sp.symbols("k_d gamma eta epsilon k_star lambda kappa", positive=True)
thetahat, phihat = sp.symbols("thetahat phihat", real=True)
m, m_min, m_max, rho = sp.symbols("m m_min m_max rho", positive=True)
s_eps = tuning_error(s, eps)
ROBUST = Assumption("robust gain", k_star >= rho / m_min)
FACTS = (Assumption("disturbance bound", sp.Abs(d) <= rho), Assumption("slope bounds", sp.And(m_min <= m, m <= m_max)))


def fields(**changes) -> dict:
    """The fields a declaration cannot do without."""
    given = dict(  # noqa: C408 (the fields as keywords, as a declaration writes them)
        title="a scalar law", source="tests", plant=PLANT, true_values={a: 1.0, b: 2.0}, reference=sp.sin(t),
        initial_state=(1.5,), dead_zone=DeadZone(b_r=0.4, b_l=-0.3, m_r=1.1),
        bounds=DeadZoneBounds(b_r=(0.1, 0.5), b_l=(-0.5, -0.1), m=(0.8, 1.2)),
        command=-k_d * s + phihat * u_fd + thetahat * Y - k_star * sat(s / eps),
        estimates={thetahat: Estimate(-gamma * Y * s_eps, gain=gamma), phihat: Estimate(-eta * u_fd * s_eps, gain=eta)},
        design_values={k_d: 4.0, gamma: 1.0, eta: 1.0, eps: 0.05, k_star: 1.0, lam: 1.0},
        hypotheses=(*FACTS, ROBUST), claims=(Claim("C1", -k_d * s_eps**2),),
    )
    given.update(changes)
    return given


def test_every_field_defaulted():
    case = dzsym.declare("scalar", **fields())
    derivation, = case.derivations
    assert derivation.lyapunov == dzsym.adaptive_lyapunov(PLANT, s_eps, (thetahat,), phihat, gamma, eta, m)
    assert case.loop.outputs["V"] == derivation.lyapunov.xreplace(case.loop.realization)
    assert derivation.design == (k_d, gamma, eta, eps, k_star, m_min, m_max, rho)
    assert case.state_box == {"x": (-2.0, 2.0)}  # |x(0)| = 1.5: within 2
    assert case.horizons == DEFAULT_HORIZONS
    assert case.properties == ("bounded", "in_sets", "lyapunov", "dissipation", "energy", "rate")
    assert case.dissipation.rates == (("k_d", "s_eps"),) and case.dissipation.claim == "C1: V' <= -k_d s_eps^2"
    assert case.hypothesis_values == {"m_min": 0.8, "m_max": 1.2, "rho": 0.6}
    assert [r.name for r in case.design_conditions()] == ["robust gain", "linear part"]
    assert case.loop.initial_state == (1.5, 0.0, 0.0) and case.presets == {} and case.studies == ()
    assert all(agreement.holds for agreement in case.agreement())
    derived = set(case.declaration.derived)
    assert {"lyapunov", "state_box", "horizons", "properties", "dissipation", "hypothesis_values",
            "design_conditions", "filter_pole", "boundary_layer"} <= derived
    assert {row[0] for row in describe(case)} >= derived - {"property_values"}
    assert case.declaration.where.endswith(f"{Path(__file__).name}:{test_every_field_defaulted.__code__.co_firstlineno + 1}")


def test_every_field_given():
    V = s_eps**2 / (2 * b * m) + (thetahat - a / (b * m)) ** 2 / (2 * gamma) + (phihat - 1 / (b * m)) ** 2 / (2 * eta)
    rate = dzsym.Dissipation(rates=(("k_d", "s_eps"),), claim="C1 as I say it")
    horizons = Horizons(dt=1e-3, t_final=2.0, check=0.5)
    finding = dzsym.declare("scalar", **fields()).derivations[0].with_claims(
        Claim("C1-no-gain", -k_d * s_eps**2, expect="refuted", without=("robust gain",)), name="scalar-finding")
    case = dzsym.declare(
        "scalar", **fields(design_values={k_d: 4.0, gamma: 1.0, eta: 1.0, eps: 0.05, k_star: 1.0, other: 2.0},
                           estimates={thetahat: Estimate(-gamma * Y * s_eps, start=0.25),
                                      phihat: Estimate(-eta * u_fd * s_eps, start=0.5)}),
        filter_pole=other, boundary_layer=eps, lyapunov=V, outputs={"Ys": Y * s}, findings=(finding,),
        state_box={"x": (-3.0, 3.0)}, tied_states={}, horizons=horizons, properties=("lyapunov", "energy"),
        dissipation=rate, property_values={"extra": 1.0}, hypothesis_values={"m_min": 0.8},
        design_conditions=lambda: [], design_ranges={"epsilon": (0.02, 0.05)},  # noqa: PIE807
        presets={"slow": dzsym.Preset(parameters={"k_d": 2.0})}, preset="slow", studies=(), state_spreads=(1.0,),
        estimate_box=(0.1, 0.2), claim_values={}, benchmark=None,
    )
    assert case.derivations[0].lyapunov == V and case.derivations[1].name == "scalar-finding"
    assert case.loop.outputs["V"] == V.xreplace(case.loop.realization) and "Ys" in case.loop.outputs
    assert case.loop.initial_state == (1.5, 0.25, 0.5)
    assert case.state_box == {"x": (-3.0, 3.0)} and case.horizons == horizons and case.dissipation == rate
    assert case.properties == ("lyapunov", "energy") and case.property_values == {"extra": 1.0}
    assert case.hypothesis_values == {"m_min": 0.8} and case.design_conditions() == []
    assert case.design_ranges == {"epsilon": (0.02, 0.05)} and case.preset == "slow"
    assert case.state_spreads == (1.0,) and case.estimate_box == (0.1, 0.2)
    assert case.declaration.derived == {}
    # the filter pole is the one named: the loop's s is x_tilde_1 + ... with kappa, never lambda
    assert lam not in case.loop.parameters and other in case.loop.parameters


def test_rebuild_builds_proof_and_loop_from_another_law():
    case = dzsym.declare("scalar", **fields())
    edited = dataclasses.replace(case.law, command=case.law.command.xreplace({k_d: 2 * k_d}))
    rebuilt = case.rebuild(edited)
    assert rebuilt.law is edited and rebuilt.studies == ()
    assert rebuilt.derivations[0].dynamics[s] != case.derivations[0].dynamics[s]
    assert rebuilt.loop.laws["controller"]["v"] != case.loop.laws["controller"]["v"]
    assert all(agreement.holds for agreement in rebuilt.agreement())


def test_a_supply_term_makes_the_properties_dissipative():
    delta, gamma_inf, h = sp.symbols("delta gamma_inf h", positive=True)
    v_h = -s / (2 * delta)
    case = dzsym.declare("scalar", **fields(
        command=-k_d * s + phihat * u_fd + thetahat * Y + v_h,
        estimates={thetahat: Estimate(-gamma * Y * s, gain=gamma), phihat: Estimate(-eta * u_fd * s, gain=eta)},
        design_values={k_d: 10.0, gamma: 1.0, eta: 1.0, delta: 0.01, lam: 1.0},
        hypotheses=(Assumption("HJI", -k_d + (1 / gamma_inf**2 - 1 / delta) / 4 + h <= 0),),
        claims=(Claim("S1", -h * s**2 - delta * v_h**2 + gamma_inf**2 * (d / m) ** 2),)),
        claim_values={gamma_inf: 0.1, h: 1.0}, outputs={"v_h": v_h})
    assert case.dissipation.rates == (("h", "s"), ("delta", "v_h"))
    assert case.dissipation.supply == ("gamma_inf", "d_over_m")
    assert "lyapunov" not in case.properties and "dissipation" in case.properties
    assert case.property_values == {"h": 1.0, "gamma_inf": 0.1}
    assert case.hypothesis_values == {"gamma_inf": 0.1, "h": 1.0}  # no hypothesis uses the known bounds


def test_a_decay_rate_and_an_offset_make_the_bound_ultimate():
    c0, d0 = sp.symbols("c_0 d_0", positive=True)
    V = dzsym.adaptive_lyapunov(PLANT, s_eps, (thetahat,), phihat, gamma, eta, m)
    case = dzsym.declare("scalar", **fields(claims=(Claim("G1", -c0 * V + d0),)), lyapunov=V,
                         claim_values={c0: 0.1, d0: 0.5})
    law = case.dissipation
    assert (law.rates, law.decay, law.offset, law.claim) == ((), "c_0", "d_0", "G1: V' <= -c_0 V + d_0")
    assert "ultimate" in case.properties and "lyapunov" not in case.properties
    assert case.property_values == {"c_0": 0.1, "d_0": 0.5}


def test_a_claim_that_is_no_rate_inequality_claims_no_properties():
    case = dzsym.declare("scalar", **fields(claims=(Claim("C1", -k_d * s_eps**2 + s_eps * d),)))
    assert case.dissipation is None and case.properties == ()
    assert "no claim reads as" in case.declaration.derived["properties"]


# -- refusals: each names the field and shows the line to add ---------------------------------------------

REFUSALS = [
    ("name", lambda: dzsym.declare(**fields()), "needs the law's name first: declare(\"my_law\""),
    ("title", lambda: dzsym.declare("scalar", **{k: v for k, v in fields().items() if k != "title"}),
     "has no title; add the line  title="),
    ("source", lambda: dzsym.declare("scalar", **{k: v for k, v in fields().items() if k != "source"}),
     "has no source; add the line  source="),
    ("plant", lambda: dzsym.declare("scalar", **fields(plant=None)), "has no plant; add the line  plant=dzsym.PlantA("),
    ("plant type", lambda: dzsym.declare("scalar", **fields(plant="x' = u")), "is neither a dzsym.PlantA"),
    ("true_values", lambda: dzsym.declare("scalar", **fields(true_values=None)),
     "has no true_values; add the line  true_values={a: 1.0, b: 1.0},"),
    ("a true value", lambda: dzsym.declare("scalar", **fields(true_values={a: 1.0})),
     "true_values has no value for b; add them: true_values={..., b: 1.0}"),
    ("dead_zone", lambda: dzsym.declare("scalar", **fields(dead_zone=None)), "has no dead_zone; add the line  dead_zone="),
    ("dead_zone type", lambda: dzsym.declare("scalar", **fields(dead_zone=(0.4, -0.3))), "is not a dzsym.DeadZone"),
    ("bounds", lambda: dzsym.declare("scalar", **fields(bounds=None)), "has no bounds; add the line  bounds="),
    ("bounds type", lambda: dzsym.declare("scalar", **fields(bounds=(0.1, 0.5))), "is not a dzsym.DeadZoneBounds"),
    ("reference", lambda: dzsym.declare("scalar", **fields(reference=None)), "has no reference; add the line  reference=sp.sin(t),"),
    ("initial_state", lambda: dzsym.declare("scalar", **fields(initial_state=None)),
     "has no initial_state; add the line  initial_state=(0.0,),"),
    ("initial_state size", lambda: dzsym.declare("scalar", **fields(initial_state=(0.0, 1.0))),
     "initial_state=(0.0, 1.0) has 2 entries for the plant's 1 states"),
    ("example and fields", lambda: dzsym.declare("scalar", **fields(example=dzsym.wang2004_example())),
     "example=... already gives"),
    ("example type", lambda: dzsym.declare("scalar", title="t", source="s", example="wang2004"), "is not a dzsym.Example"),
    ("design_values", lambda: dzsym.declare("scalar", **fields(design_values=None)),
     "has no design_values; add the line  design_values="),
    ("command", lambda: dzsym.declare("scalar", **fields(command=None)), "has no command; add the line  command="),
    ("estimates", lambda: dzsym.declare("scalar", **fields(estimates=None)), "has no estimates; add the line  estimates="),
    ("estimate type", lambda: dzsym.declare("scalar", **fields(estimates={thetahat: -gamma * Y * s_eps, phihat: 0})),
     "is not a dzsym.Estimate; write thetahat: dzsym.Estimate("),
    ("estimate key", lambda: dzsym.declare("scalar", **fields(estimates={"thetahat": Estimate(0)})), "is not a sympy Symbol"),
    ("claims", lambda: dzsym.declare("scalar", **fields(claims=None)), "has no claims; add the line  claims=(dzsym.Claim("),
    ("claim type", lambda: dzsym.declare("scalar", **fields(claims=("V' <= 0",))), "must be a non-empty tuple of dzsym.Claim"),
    ("filter pole", lambda: dzsym.declare("scalar", **fields(design_values={k_d: 4.0, gamma: 1.0, eta: 1.0, eps: 0.05,
                                                                             k_star: 1.0})),
     "no filter pole: add a design value named lambda"),
    ("filter pole not designed", lambda: dzsym.declare("scalar", **fields(), filter_pole=other),
     "filter_pole=kappa is not one of design_values; add it there: design_values={..., kappa: 1.0}"),
    ("estimate count", lambda: dzsym.declare("scalar", **fields(estimates={thetahat: Estimate(0, gain=gamma)})),
     "the standard V needs 2 estimates"),
    ("undeclared symbol", lambda: dzsym.declare("scalar", **fields(claims=(Claim("C1", -other * s_eps**2),))),
     "claim 'C1' uses kappa, which is neither a signal, an estimate, an unknown nor a design value: add it to "
     "design_values={..., kappa: 1.0} (a loop parameter) or claim_values={..., kappa: 1.0}"),
    ("finding needs functions", lambda: dzsym.declare("scalar", **fields(), findings=(
        dzsym.Variant("scalar-other", dzsym.signals_of(PLANT), ()),)),
     "finding 'scalar-other' reads the law at other signals, so command, estimates, hypotheses must be functions"),
    ("estimate gain", lambda: dzsym.declare("scalar", **fields(estimates={thetahat: Estimate(0), phihat: Estimate(0, gain=eta)})),
     "the standard V needs the gain of thetahat: write thetahat: dzsym.Estimate(rate, gain=gamma, ...)"),
]


@pytest.mark.parametrize("build, expected", [pytest.param(build, text, id=label) for label, build, text in REFUSALS])
def test_each_refusal_names_the_field_and_the_line_to_add(build, expected):
    with pytest.raises(DerivationError) as caught:
        build()
    message = str(caught.value)
    assert expected in message and "\n" not in message


def test_the_loader_says_the_file_and_line_of_the_declaration(tmp_path, capsys):
    law = tmp_path / "my_law.py"
    law.write_text("import dzsym\n\n\nCASE = dzsym.declare(\n    \"my_law\",\n    title=\"mine\",\n)\n", encoding="utf-8")
    from dzsym.cli import main
    assert main(["verify", str(law)]) == 64
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{law}:4: law 'my_law': declare(...) has no source" in err
    law.write_text("import dzsym\nx = 1\nCASE = dzsym.Case(name=1, title='', source='', derivations=())\n",
                   encoding="utf-8")
    assert main(["verify", str(law)]) == 64
    assert f"{law}:3: case name=1 must be a non-empty string" in capsys.readouterr().err
    law.write_text("import dzsym\n\nCASE = dzsym.Case(name='mine')\n", encoding="utf-8")
    assert main(["verify", str(law)]) == 64
    assert f"failed at {law}:3: TypeError: Case.__init__() missing" in capsys.readouterr().err


def test_list_shows_what_was_derived(capsys):
    from dzsym.cli import main
    main(["list", str(ROOT / "docs" / "examples" / "first_order.py")])
    out = capsys.readouterr().out
    assert "declared at" in out and "given: title, source, plant" in out
    for shown in ("lyapunov (derived: the standard adaptive candidate", "state_box (derived:", "x in [-1, 1]",
                  "horizons (derived: the defaults", "properties (derived:", "hypothesis_values (derived:",
                  "m_min=0.8, m_max=1.2, rho=0.6", "dissipation (derived:", "F1: V' <= -k_d s_eps^2"):
        assert shown in out
