from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from dzsym import (
    ModelError,
    compare_printed_lambda,
    in_omega_eps,
    lambda_v_vector,
    lambda_vector,
    omega_eps_bounds,
    sat,
    tuning_error,
)

LAM = sp.Symbol("lambda", positive=True)


@pytest.mark.parametrize("n", range(1, 9))
def test_lambda_is_expansion_of_filter(n):
    """s = Lambda^T x_tilde equals (d/dt + lambda)^(n-1) applied to x_tilde."""
    t = sp.Symbol("t")
    e = sp.Function("e")(t)
    filtered = e
    for _ in range(n - 1):
        filtered = sp.diff(filtered, t) + LAM * filtered
    expected = sp.expand(filtered)
    got = sum(c * sp.diff(e, t, k) for k, c in enumerate(lambda_vector(n, LAM)))
    assert sp.expand(got - expected) == 0


@pytest.mark.parametrize("n", range(1, 9))
def test_lambda_v_gives_derivative_of_s(n):
    """s' = Lambda_v^T x_tilde + x_tilde^(n)."""
    t = sp.Symbol("t")
    e = sp.Function("e")(t)
    s = sum(c * sp.diff(e, t, k) for k, c in enumerate(lambda_vector(n, LAM)))
    rhs = sum(c * sp.diff(e, t, k) for k, c in enumerate(lambda_v_vector(n, LAM))) + sp.diff(e, t, n)
    assert sp.expand(sp.diff(s, t) - rhs) == 0


def test_printed_lambda_differs_from_order_five():
    agree = [n for n in range(1, 9) if compare_printed_lambda(n).agrees]
    assert agree == [1, 2, 3, 4]
    assert compare_printed_lambda(5).differing_entries == (2,)


def test_sat_and_tuning_error():
    x = sp.Symbol("x", real=True)
    eps = sp.Symbol("epsilon", positive=True)
    assert sat(sp.Rational(1, 2)) == sp.Rational(1, 2)
    assert sat(5) == 1 and sat(-5) == -1
    s_eps = tuning_error(x, eps)
    assert s_eps.subs(x, eps / 2) == 0
    assert s_eps.subs(x, 3 * eps) == 2 * eps
    # d/dt (s_eps^2/2) = s_eps s' wherever it is differentiable (off |s| = eps)
    derivative = sp.diff(s_eps**2 / 2, x)
    for value in (-3, -sp.Rational(1, 2), sp.Rational(1, 3), 2):
        point = {x: value * eps}
        assert sp.simplify((derivative - s_eps).subs(point)) == 0


def _filter_response(s_values, dt, n, lam):
    """x_tilde and its derivatives driven by s through (d/dt + lambda)^(n-1) x_tilde = s."""
    import control

    # x_tilde = s / (p + lambda)^(n-1); its i-th derivative is p^i / (p + lambda)^(n-1).
    den = np.poly1d([1.0, lam]) ** (n - 1)
    times = np.arange(len(s_values)) * dt
    out = []
    for i in range(n):
        num = np.poly1d([1.0] + [0.0] * i)
        sys = control.tf(num.coeffs, den.coeffs)
        if i == n - 1:
            sys = sys  # proper: p^(n-1)/(p+lambda)^(n-1)
        response = control.forced_response(sys, times, s_values)
        out.append(response.outputs)
    return np.array(out)


@pytest.mark.parametrize("n", [2, 3])
def test_omega_eps_contains_filtered_bounded_signal(n):
    """If |s| <= eps from t = 0 (zero initial error), x_tilde stays in Omega_eps."""
    rng = np.random.default_rng(1)
    lam, eps, dt = 4.0, 0.1, 1e-3
    s_values = eps * np.clip(np.cumsum(rng.normal(size=4000)) / 20, -1, 1)
    s_values[rng.random(4000) < 0.01] = eps  # excursions to the edge of the layer
    errors = _filter_response(s_values, dt, n, lam)
    bounds = np.array([float(b) for b in omega_eps_bounds(n, lam, eps)])
    assert np.all(np.abs(errors).max(axis=1) <= bounds + 1e-9)
    assert in_omega_eps(errors[:, -1], lam, eps)


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: lambda_vector(0, 1.0), "n"),
        (lambda: lambda_vector(2.5, 1.0), "n"),
        (lambda: lambda_vector(3, 0.0), "lambda"),
        (lambda: lambda_vector(3, -2), "lambda"),
        (lambda: tuning_error(sp.Symbol("s"), 0), "eps"),
        (lambda: omega_eps_bounds(2, 1.0, -0.1), "eps"),
    ],
)
def test_bad_filter_arguments(call, field):
    with pytest.raises(ModelError, match=field):
        call()
