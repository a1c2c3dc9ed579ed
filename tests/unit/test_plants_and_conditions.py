from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from dzsym.errors import ModelError
from dzsym.load import load_case
from dzsym.model.conditions import check_hji, check_linear_part, check_observer_dissipation, check_robust_gain
from dzsym.model.examples import LUGRE_READING, bundled_examples, lugre_link_example, wang2004_example
from dzsym.model.plants import PlantA, PlantB

t = sp.Symbol("t", real=True)
x1, x2 = sp.symbols("x_1 x_2", real=True)


def test_wang2004_plant_matches_eq_22():
    example = wang2004_example()
    a1, a2, a3 = example.plant.coefficients
    u = example.plant.actuator
    expected = (
        a1 * (1 - sp.exp(-x1)) / (1 + sp.exp(-x1))
        - a2 * (x2**2 + 2 * x1) * sp.sin(x2)
        - sp.Rational(1, 2) * a3 * x1 * sp.sin(3 * t)
        + example.plant.gain * u
    )
    assert sp.simplify(example.plant.highest_derivative() - expected) == 0


def test_lugre_class_b_form_matches_friction_model():
    """x2' of the class-B form equals (u - F)/J with the LuGre F, when both observers see z."""
    example = lugre_link_example()
    plant = example.plant
    q, qd = plant.states
    z = sp.Symbol("z", real=True)
    s1, s2, s3 = plant.parameters
    r = {k: sp.nsimplify(v) for k, v in LUGRE_READING.items()}
    g = r["F_c"] + (r["F_s"] - r["F_c"]) * sp.exp(-((qd / r["v_s"]) ** 2))
    z_rate = qd - r["sigma_0"] * sp.Abs(qd) * z / g
    friction = s1 * z + s2 * z_rate + s3 * qd
    x_rate, z_rates = plant.rates()
    same_z = {plant.unmeasured[0]: z, plant.unmeasured[1]: z}
    assert sp.simplify(x_rate[1].subs(same_z) - (plant.actuator - friction) / r["J"]) == 0
    assert all(sp.simplify(rate.subs(same_z) - z_rate) == 0 for rate in z_rates)
    assert plant.coupling_columns() == (0, 1)


def test_bundled_design_checks_report_projection_finding():
    results = {r.name: r for r in load_case("jasim_t1").design_conditions()}
    assert results["observer dissipation"].holds
    assert results["linear part"].holds
    # Under our reading of the lost symbols the paper's Psi sets exclude the true |Psi|.
    assert results["projection Psi_1"].status == "violated"
    assert results["projection Psi_1"].values["true"] == pytest.approx(11 / 0.85)
    assert set(bundled_examples()) == {"wang2004", "lugre_link"}


def test_robust_gain_and_hji():
    bounds = wang2004_example().bounds
    assert check_robust_gain(2.5, bounds).holds
    weak = check_robust_gain(0.9, bounds)
    assert weak.status == "violated" and weak.values["rho/m_min"] == pytest.approx(0.875 / 0.85)
    assert check_hji(10, 0.1, 0.01, 1).holds
    bad = check_hji(1, 0.05, 0.01, 1)
    assert bad.status == "violated" and bad.values["lhs"] > 0


def test_linear_part_detects_uncontrollable_pair():
    ok = check_linear_part(np.array([[0, 1], [0, 0]]), np.array([0, 2.0]))
    assert ok.holds and np.all(np.linalg.eigvalsh(np.array(ok.values["P"])) > 0)
    bad = check_linear_part(np.array([[0, 1], [0, 0]]), np.array([2.0, 0]))
    assert bad.status == "violated"


def test_observer_dissipation_finds_violation():
    v = sp.Symbol("v", real=True)
    result = check_observer_dissipation([[v - 1]], [1.0], [0.0], {v: (-2.0, 2.0)})
    assert result.status == "violated"
    point = result.values["at"]["v"]
    assert point > 1
    proof = check_observer_dissipation([[-(v**2) - 1]], [1.0], [1.0], {v: (-2.0, 2.0)})
    assert proof.holds


def _class_b(**changes):
    q, qd, z1, z2 = sp.symbols("q qd z1 z2", real=True)
    th1, th2 = sp.symbols("th1 th2", positive=True)
    fields = dict(
        name="toy", states=(q, qd), unmeasured=(z1, z2), parameters=(th1, th2), parameter_signs=(1, 1),
        input_gain=1, f0=0, f=(0, -qd), G=[[1, 0], [0, qd]], B=[[-1, 0], [0, -2]], a=(qd, qd), time=t,
    )
    fields.update(changes)
    return PlantB(**fields)


@pytest.mark.parametrize(
    ("changes", "pattern"),
    [
        ({"G": [[1, 1], [0, 1]]}, "G row 0"),
        ({"G": [[1, 0, 0], [0, 1, 0]]}, "G has shape"),
        ({"B": [[-1, 0.5], [0, -1]]}, "off-diagonal"),
        ({"B": [[-1, 0]]}, "B has shape"),
        ({"input_gain": -1}, "input_gain=-1"),
        ({"parameter_signs": (1, 0)}, "parameter_signs"),
        ({"f": (0,)}, "f has 1"),
        ({"states": ()}, "states"),
    ],
)
def test_bad_class_b_input(changes, pattern):
    with pytest.raises(ModelError, match=pattern):
        _class_b(**changes)


def test_bad_class_a_input():
    a1 = sp.Symbol("a1")
    with pytest.raises(ModelError, match="gain=-2"):
        PlantA("p", (x1, x2), (a1,), (x1,), -2, t)
    with pytest.raises(ModelError, match="regressors"):
        PlantA("p", (x1, x2), (a1,), (x1, x2), sp.Symbol("b", positive=True), t)


def test_class_b_toy_rates():
    plant = _class_b()
    x_rate, z_rate = plant.rates()
    assert x_rate[0] == plant.states[1]
    assert sp.expand(z_rate[0] - (-plant.unmeasured[0] + plant.states[1])) == 0
