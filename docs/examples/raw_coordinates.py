"""Theorem 1 of paper 000 stated in raw error coordinates, as a user writing an n-th order plant would.

The bundled derivation (``dzsym verify jasim_t1``) has the filtered error ``s`` as a state. Here the
same law, not retyped, is restated in ``(x_tilde_1, ..., x_tilde_n)`` with ``s := Lambda^T x_tilde``
(``Lambda`` the coefficients of ``(p + lambda)^(n-1)``) and the chain ``x_tilde_i' = x_tilde_(i+1)``,
``x_tilde_n' = s' - sum_(i<n) Lambda_i x_tilde_(i+1)`` (:func:`dzsym.derive.coordinates.in_error_coordinates`).
The prover finds the change of variables ``sigma_1 = Lambda^T x_tilde`` itself, checks it invertible
and decides the claim in it; the verdict's method names it. A flipped adaptation law in the same
coordinates must still be refuted, with the counterexample given in ``x_tilde``::

    dzsym verify docs/examples/raw_coordinates.py

    claims  T1-raw-3, T1-raw-4: theorem 1 for n = 3 and n = 4 (proved);
            T1-raw-3-flipped: Phi_hat' with its sign flipped (refuted).
"""

from dataclasses import replace

import sympy as sp

from dzsym.derive.coordinates import in_error_coordinates
from dzsym.derive.derivation import REFUTED
from dzsym.load import load_case


def _by_name(symbols, name):
    return next(symbol for symbol in symbols if symbol.name == name)


def raw_theorem_1(n: int, *, flipped: bool = False):
    """Theorem 1's derivation in ``x_tilde_1..x_tilde_n``; ``flipped``: with ``Phi_hat'`` negated."""
    case = load_case("jasim_t1")
    bundled = case.derivations[0]
    s = _by_name(bundled.states, "s")
    lam = _by_name(case.law.design, "lambda")
    phi_hat = next(iter(case.law.estimates))
    source = bundled.with_rate(phi_hat, -bundled.dynamics[phi_hat]) if flipped else bundled
    x_tilde = sp.symbols(f"xtilde_1:{n + 1}", real=True)
    suffix = f"raw-{n}" + ("-flipped" if flipped else "")
    raw = in_error_coordinates(source, s, x_tilde, lam, name=f"jasim_t1-{suffix}")
    (claim,) = raw.claims
    claim = replace(claim, id=f"T1-{suffix}", expect=REFUTED if flipped else claim.expect,
                    statement=f"{claim.statement}, in x_tilde_1..x_tilde_{n}"
                    + ("; Phi_hat' sign flipped" if flipped else ""))
    return raw.with_claims(claim)


def derivations():
    return [raw_theorem_1(3), raw_theorem_1(4), raw_theorem_1(3, flipped=True)]
