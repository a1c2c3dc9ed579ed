"""dzsym: check, compile and test adaptive control laws for plants with an unknown dead zone.

The public face is curated here; everything heavy (z3, casadi, the bundled derivations) is
imported lazily by the functions that need it, so ``import dzsym`` stays fast.
"""

from __future__ import annotations

from dzsym.errors import (
    CodegenError,
    DerivationError,
    DerivationWarning,
    DzsymError,
    DzsymWarning,
    ModelError,
    SimulationError,
    SolverError,
    UnsupportedExpressionError,
)
from dzsym.model.conditions import (
    ConditionResult,
    check_hji,
    check_linear_part,
    check_observer_dissipation,
    check_projection_bounds,
    check_robust_gain,
    design_checks,
)
from dzsym.model.deadzone import (
    DeadZone,
    DeadZoneBounds,
    dead_zone,
    dead_zone_disturbance,
    dead_zone_numpy,
    prove_disturbance_bound,
)
from dzsym.model.examples import Example, bundled_examples, lugre_link_example, wang2004_example
from dzsym.model.filtered_error import (
    compare_printed_lambda,
    filtered_error,
    in_omega_eps,
    lambda_v_vector,
    lambda_vector,
    omega_eps_bounds,
    printed_lambda_vector,
    sat,
    tuning_error,
)
from dzsym.model.plants import PlantA, PlantB

__version__ = "0.1.0"

__all__ = [
    "CodegenError",
    "ConditionResult",
    "DeadZone",
    "DeadZoneBounds",
    "DerivationError",
    "DerivationWarning",
    "DzsymError",
    "DzsymWarning",
    "Example",
    "ModelError",
    "PlantA",
    "PlantB",
    "SimulationError",
    "SolverError",
    "UnsupportedExpressionError",
    "bundled_examples",
    "check_hji",
    "check_linear_part",
    "check_observer_dissipation",
    "check_projection_bounds",
    "check_robust_gain",
    "compare_printed_lambda",
    "dead_zone",
    "dead_zone_disturbance",
    "dead_zone_numpy",
    "design_checks",
    "filtered_error",
    "in_omega_eps",
    "lambda_v_vector",
    "lambda_vector",
    "lugre_link_example",
    "omega_eps_bounds",
    "printed_lambda_vector",
    "prove_disturbance_bound",
    "sat",
    "tuning_error",
    "wang2004_example",
]
