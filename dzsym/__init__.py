"""dzsym: check, compile and test adaptive control laws for plants with an unknown dead zone.

The public face: what a user writes (a :class:`Case` with its :class:`Derivation`, claims and
assumptions, built with the class A or class B closed-loop builders or written directly) and what
they call on it (:func:`load_case`, :func:`verify`, :func:`generate`, :func:`simulate`, the
property checks and the hypothesis strategies). Names are imported on first use, so
``import dzsym`` stays light: z3, CasADi and matplotlib load only when something needs them.

Examples
--------
>>> import dzsym
>>> case = dzsym.load_case("wang2004")
>>> [claim.id for _, claim in case.claims]
['W1']
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

#: Every public name and the module that defines it.
_HOMES = {
    # the declaration of a law
    "declare": "dzsym.derive.declare",
    "Estimate": "dzsym.derive.declare",
    "signals_of": "dzsym.derive.declare",
    "Variant": "dzsym.derive.declare",
    "class_b_unknowns": "dzsym.derive.declare",
    "Case": "dzsym.derive.case",
    "Preset": "dzsym.derive.case",
    "Dissipation": "dzsym.derive.case",
    "Study": "dzsym.derive.case",
    "Benchmark": "dzsym.derive.case",
    "check_agreement": "dzsym.derive.case",
    "Derivation": "dzsym.derive.derivation",
    "Claim": "dzsym.derive.derivation",
    "Assumption": "dzsym.derive.derivation",
    "PROVED": "dzsym.derive.derivation",
    "REFUTED": "dzsym.derive.derivation",
    "positive_definite": "dzsym.derive.assumptions",
    "positive_semidefinite": "dzsym.derive.assumptions",
    "matrix_inequality": "dzsym.derive.assumptions",
    "change_of_variables": "dzsym.derive.coordinates",
    "in_error_coordinates": "dzsym.derive.coordinates",
    "AdaptiveLaw": "dzsym.derive.closed_loop",
    "ClosedLoop": "dzsym.derive.closed_loop",
    "class_a_signals": "dzsym.derive.class_a",
    "class_a_dynamics": "dzsym.derive.class_a",
    "class_a_closed_loop": "dzsym.derive.class_a",
    "StrictFeedbackPlant": "dzsym.derive.backstepping",
    "tuning_function_design": "dzsym.derive.backstepping",
    "backstepping_derivations": "dzsym.derive.backstepping",
    "backstepping_closed_loop": "dzsym.derive.backstepping",
    "adaptive_lyapunov": "dzsym.derive.class_a",
    "initial_estimate_presets": "dzsym.derive.class_a",
    "class_b_signals": "dzsym.derive.class_b",
    "class_b_closed_loop": "dzsym.derive.class_b",
    "manipulator_case": "dzsym.derive.manipulator",
    "manipulator_law": "dzsym.derive.manipulator",
    "manipulator_derivation": "dzsym.derive.manipulator",
    "manipulator_signals": "dzsym.derive.manipulator",
    "EulerLagrangePlant": "dzsym.model.mechanics",
    "christoffel_coriolis": "dzsym.model.mechanics",
    # plants, dead zones and design conditions
    "PlantA": "dzsym.model.plants",
    "PlantB": "dzsym.model.plants",
    "Example": "dzsym.model.examples",
    "Horizons": "dzsym.model.examples",
    "bundled_examples": "dzsym.model.examples",
    "wang2004_example": "dzsym.model.examples",
    "lugre_link_example": "dzsym.model.examples",
    "DeadZone": "dzsym.model.deadzone",
    "DeadZoneBounds": "dzsym.model.deadzone",
    "dead_zone": "dzsym.model.deadzone",
    "dead_zone_disturbance": "dzsym.model.deadzone",
    "dead_zone_numpy": "dzsym.model.deadzone",
    "prove_disturbance_bound": "dzsym.model.deadzone",
    "sat": "dzsym.model.filtered_error",
    "tuning_error": "dzsym.model.filtered_error",
    "filtered_error": "dzsym.model.filtered_error",
    "lambda_vector": "dzsym.model.filtered_error",
    "lambda_v_vector": "dzsym.model.filtered_error",
    "printed_lambda_vector": "dzsym.model.filtered_error",
    "compare_printed_lambda": "dzsym.model.filtered_error",
    "omega_eps_bounds": "dzsym.model.filtered_error",
    "in_omega_eps": "dzsym.model.filtered_error",
    "ConditionResult": "dzsym.model.conditions",
    "check_robust_gain": "dzsym.model.conditions",
    "check_hji": "dzsym.model.conditions",
    "check_linear_part": "dzsym.model.conditions",
    "check_plant_linear_part": "dzsym.model.conditions",
    "check_observer_dissipation": "dzsym.model.conditions",
    "check_projection_bounds": "dzsym.model.conditions",
    "check_projection_sets": "dzsym.model.conditions",
    # the stages
    "load_case": "dzsym.load",
    "load_cases": "dzsym.load",
    "verify": ("dzsym.prove.suite", "verify_case"),
    "generate": "dzsym.codegen.emit",
    "simulate": ("dzsym", "simulate"),  # the package dzsym.simulate, callable as its simulate()
    "to_iosystem": "dzsym.simulate.python_control",
    "check_case": "dzsym.testing.properties",
    "check_draw": "dzsym.testing.properties",
    "case_draws": "dzsym.testing.strategies",
    "dead_zones": "dzsym.testing.strategies",
    "run_sweep": "dzsym.sweep.local",
    # errors
    "DzsymError": "dzsym.errors",
    "ModelError": "dzsym.errors",
    "DerivationError": "dzsym.errors",
    "UnsupportedExpressionError": "dzsym.errors",
    "CodegenError": "dzsym.errors",
    "SimulationError": "dzsym.errors",
    "SolverError": "dzsym.errors",
    "DzsymWarning": "dzsym.errors",
    "DerivationWarning": "dzsym.errors",
}

__all__ = sorted(_HOMES)


def __getattr__(name):
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'dzsym' has no attribute {name!r}")
    module, attribute = home if isinstance(home, tuple) else (home, name)
    if (module, attribute) == ("dzsym", "simulate"):
        value = importlib.import_module("dzsym.simulate")
    else:
        value = getattr(importlib.import_module(module), attribute)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__():
    return sorted([*__all__, "__version__"])
