"""The claimed rate inequality read at every sample of a run: ``V'`` by the chain rule through the loop.

A proved claim ``V' <= -sum_i rate_i signal_i^2 + gain^2 supply^2`` holds at *every* state that
satisfies its hypotheses, so it holds at every state a run visits, whatever the integrator's error:
``V'(t, x) = dV/dt + grad_x V . f(t, x)`` is evaluated exactly (CasADi's algorithmic
differentiation of the loop's own ``V`` output, times the loop's own right-hand side, projection
switches included), not differenced along the run. The check therefore has no step-size error:
what is left is rounding, bounded below, so this is the strict form of "the claimed rate, over
every window" (a window of zero width), and an edit of a law that leaves a cross term in ``V'``
shows at the first sample where the term outweighs the claim's slack.

Notes
-----
**Rounding bound.** Evaluating an expression with ``n`` floating-point operations commits at most
``n u M`` to first order, ``u = 2^-53`` the unit roundoff and ``M`` the expression evaluated with
every sum replaced by the sum of its terms' magnitudes (the standard forward error bound of a sum
of products, Higham, *Accuracy and Stability of Numerical Algorithms*, ch. 3 and 4). ``M`` is built
here as ``|dV/dt| + sum_j |dV/dx_j| |f_j|_+`` with ``|f_j|_+`` each right-hand side component's own
magnitude expression (:func:`magnitude`), so cancellation inside ``f_j`` (a plant rate that is a
difference of large terms) is counted too; ``n`` is the operation count of the compiled rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi
import numpy as np
import sympy as sp

from dzsym.codegen.evaluate import evaluate
from dzsym.codegen.to_casadi import CasadiTranslator
from dzsym.errors import ModelError
from dzsym.simulate.integrate import functions_for

__all__ = ["RateAlongRun", "magnitude", "rate_along_run", "rate_function", "UNIT_ROUNDOFF"]

UNIT_ROUNDOFF = 2.0**-53


def magnitude(expr) -> sp.Expr:
    """``expr`` with every sum replaced by the sum of the magnitudes of its terms.

    Products and positive integer powers keep their shape (``|ab| = |a||b|``); a Piecewise takes the
    magnitude of each branch; anything else (a function, a quotient) is taken at its absolute value.
    """
    expr = sp.sympify(expr)
    if expr.is_Number:
        return abs(expr)
    if expr.is_Add:
        return sp.Add(*[magnitude(a) for a in expr.args])
    if expr.is_Mul:
        return sp.Mul(*[magnitude(a) for a in expr.args])
    if expr.is_Pow and expr.exp.is_Integer and expr.exp > 0:
        return magnitude(expr.base) ** expr.exp
    if isinstance(expr, sp.Piecewise):
        return sp.Piecewise(*[(magnitude(e), c) for e, c in expr.args])
    return sp.Abs(expr)


@dataclass(frozen=True)
class RateAlongRun:
    """``V'`` and its rounding bound at every sample of a run (arrays of the run's length)."""

    rate: np.ndarray
    rounding: np.ndarray
    operations: int


_CACHE: dict = {}
_MAPPED: dict = {}


def _rate_function(loop) -> casadi.Function:
    """``(t, x, p) -> (V', M)`` for ``loop`` (cached by the loop object, as its Functions are)."""
    hit = _CACHE.get(id(loop))
    if hit is not None and hit[0] is loop:
        return hit[1]
    if "V" not in loop.outputs:
        raise ModelError(f"closed loop {loop.name!r} has no 'V' output to differentiate")
    functions = functions_for(loop, compiled=False)
    t = casadi.SX.sym("t")
    x = casadi.SX.sym("x", len(loop.states))
    p = casadi.SX.sym("p", len(loop.parameters))
    V = functions.outputs(t, x, p)[list(loop.outputs).index("V")]
    f = functions.rhs(t, x, p)
    dV_dt, dV_dx = casadi.jacobian(V, t), casadi.jacobian(V, x)
    symbols = {loop.time: t, **{s: x[i] for i, s in enumerate(loop.states)},
               **{s: p[i] for i, s in enumerate(loop.parameters)}}
    translator = CasadiTranslator(symbols)
    sizes = casadi.vertcat(*[translator.translate(magnitude(r)) for r in loop.rhs])
    bound = casadi.fabs(dV_dt) + casadi.mtimes(casadi.fabs(dV_dx), sizes)
    function = casadi.Function(f"{loop.name}_V_rate", [t, x, p],
                               [casadi.mtimes(dV_dx, f) + dV_dt, bound], ["t", "x", "p"], ["V_rate", "M"])
    _CACHE[id(loop)] = (loop, function)
    return function


def rate_function(loop) -> tuple:
    """``((t, x, p) -> (V', M), n)``: the (cached) rate Function of ``loop`` and its operation count ``n``
    (the rounding bound is ``n u M``); what the compiled monitor reads at every accepted step."""
    function = _rate_function(loop)
    return function, int(function.n_instructions())


def rate_along_run(loop, run) -> RateAlongRun:
    """``V'(t_k, x_k)`` at every sample ``k`` of ``run`` (a run of ``loop``) and its rounding bound ``n u M``."""
    names = list(loop.state_names)
    missing = [n for n in names if n not in run.names]
    if missing:
        raise ModelError(f"the run has no samples of the states {missing} of closed loop {loop.name!r}")
    function = _rate_function(loop)
    count = run.t.size
    X = np.vstack([np.asarray(run[n], dtype=float) for n in names])
    P = np.asarray(loop.parameter_vector(run.parameters), dtype=float)
    key = (id(function), count)
    mapped = _MAPPED.get(key)
    if mapped is None or mapped[0] is not function:  # a map per run length, kept (a sweep's runs share one)
        if len(_MAPPED) > 64:
            _MAPPED.clear()
        mapped = _MAPPED[key] = (function, function.map(count))
    rate, size = evaluate(mapped[1], run.t[None, :], X, np.tile(P[:, None], (1, count)))
    operations = int(function.n_instructions())
    return RateAlongRun(np.asarray(rate).ravel(), operations * UNIT_ROUNDOFF * np.asarray(size).ravel(), operations)
