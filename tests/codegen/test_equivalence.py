"""sympy, in-memory CasADi and compiled C agree on every bundled loop, on and near its switching surfaces.

The sympy value is computed with mpmath at 40 digits from the exact binary value of each input,
so it is the expression's value at the point, not another rounding of it. CasADi evaluates in
doubles, so its error is bounded by the conditioning of the expression, not by its value alone:
entry ``y_i`` is compared with tolerance ``1e-12 (1 + |y_i| + sum_j |dy_i/dz_j| |z_j|)`` over the
inputs ``z = (t, x, p)`` (inside the boundary layer ``v`` has a gain ``~ k*/eps`` on ``s``, so
the rounding of ``sin(2 t/5)`` in ``s`` shows in ``v`` ~300 times larger). Compiled C runs the
same operations as the in-memory Function and is held to ``1e-12 (1 + |y_i|)``. Points are drawn at
random and then pushed onto a switching surface of ``loop.switching`` (``s = +-eps``, ``s = 0``,
``v = b_r``, ``v = b_l``, or within 1e-9 of one) or onto a projection edge of ``loop.projection``
(an estimate exactly at its lower or upper bound).
"""

from __future__ import annotations

import math

import casadi
import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import assume, given
from hypothesis import strategies as st

from dzsym.codegen.to_casadi import CasadiTranslator
from dzsym.load import bundled_cases, bundled_names

RTOL = 1e-12
REFERENCE_DIGITS = 40
SURFACES = ("random", "s=+eps", "s=-eps", "s near eps", "s=0", "v=b_r", "v=b_l", "v near b_r",
            "estimate at lower", "estimate at upper")


def _mp_sat(c):
    return max(mpmath.mpf(-1), min(mpmath.mpf(1), c))


#: Below this a 40-digit argument of sign() is the residue of cancelling S against eps (S/eps) in
#: the tuning error, which is exactly 0 (a real nonzero s_eps from double inputs is > 1e-20).
SIGN_RESIDUE = mpmath.mpf(10) ** -30


def _mp_sign(c):
    return mpmath.mpf(0) if abs(c) < SIGN_RESIDUE else mpmath.sign(c)


class Reference:
    """High-precision sympy evaluation of a loop's expressions (mpmath lambdify, built once)."""

    def __init__(self, loop):
        self.loop = loop
        self.arguments = (loop.time, *loop.states, *loop.parameters)
        modules = [{"sat": _mp_sat, "sign": _mp_sign}, "mpmath"]
        pieces = {
            "rhs": list(loop.rhs),
            "outputs": list(loop.outputs.values()),
            "controller": [loop.laws["controller"]["v"]],
            "adaptation": list(loop.laws["adaptation"].values()),
            "observer": list((loop.laws.get("observer") or {}).values()),
        }
        self._functions = {kind: sp.lambdify(self.arguments, exprs, modules=modules)
                           for kind, exprs in pieces.items() if exprs}
        self._dead_zone = sp.lambdify((loop.command, *loop.parameters), loop.dead_zone, modules=modules)

    def __call__(self, kind, t, x, p) -> np.ndarray:
        with mpmath.workdps(REFERENCE_DIGITS):
            values = self._functions[kind](*[mpmath.mpf(float(a)) for a in (t, *x, *p)])
            return np.array([float(v) for v in values])

    def dead_zone(self, v, p) -> float:
        with mpmath.workdps(REFERENCE_DIGITS):
            return float(self._dead_zone(*[mpmath.mpf(float(a)) for a in (v, *p)]))


@pytest.fixture(scope="module")
def references(closed_loops) -> dict:
    return {name: Reference(loop) for name, loop in closed_loops.items()}


@pytest.fixture(scope="module")
def sensitivities(in_memory) -> dict:
    """Per loop and kind: ``(t, x, p) -> |dy/dz| |z|``, the first-order effect of rounding the inputs."""
    result = {}
    for name, functions in in_memory.items():
        loop = functions.loop
        t = casadi.SX.sym("t")
        x = casadi.SX.sym("x", len(loop.states))
        p = casadi.SX.sym("p", len(loop.parameters))
        z = casadi.vertcat(t, x, p)
        result[name] = {}
        for kind in ("rhs", "outputs", "controller", "adaptation", "observer"):
            function = getattr(functions, kind)
            if function is not None:
                y = function(t, x, p)
                bound = casadi.mtimes(casadi.fabs(casadi.jacobian(y, z)), casadi.fabs(z))
                result[name][kind] = casadi.Function(f"{kind}_sensitivity", [t, x, p], [bound])
    return result


@pytest.fixture(scope="module")
def surface_functions(closed_loops) -> dict:
    """Per loop: ``(t, x, p) -> (s, ds/dx)`` and ``(t, x, p) -> (v, dv/dx)`` for Newton's method."""
    result = {}
    for name, loop in closed_loops.items():
        t = casadi.SX.sym("t")
        x = casadi.SX.sym("x", len(loop.states))
        p = casadi.SX.sym("p", len(loop.parameters))
        symbols = {loop.time: t, **{s: x[i] for i, s in enumerate(loop.states)},
                   **{s: p[i] for i, s in enumerate(loop.parameters)}}
        translator = CasadiTranslator(symbols)
        result[name] = {}
        for key, expr in loop.switching.items():
            g = translator.translate(expr)
            result[name][key] = casadi.Function(f"{key}_newton", [t, x, p], [g, casadi.jacobian(g, x)])
    return result


def _parameter_index(loop, name):
    for i, parameter in enumerate(loop.parameters):
        if str(parameter) == name:
            return i
    return None


def _set_parameters(loop) -> set:
    return {bound for pair in loop.projection.values() for bound in pair}


@st.composite
def points(draw, *, loop, newton, surface):
    """A point ``(t, x, p)`` of ``loop``, pushed onto ``surface`` (see SURFACES)."""
    t = draw(st.floats(0.0, 20.0))
    sets = _set_parameters(loop)
    p = np.array(loop.parameter_vector())
    for i, parameter in enumerate(loop.parameters):
        if parameter not in sets:
            p[i] *= draw(st.floats(0.7, 1.4))
    x = np.array(loop.initial_state, dtype=float)
    x += np.array(draw(st.lists(st.floats(-2.0, 2.0), min_size=len(x), max_size=len(x))))
    bounds = {}
    for estimate, (lower, upper) in loop.projection.items():
        i = loop.states.index(estimate)
        lo, hi = p[loop.parameters.index(lower)], p[loop.parameters.index(upper)]
        bounds[i] = (lo, hi)
        x[i] = lo + draw(st.floats(0.0, 1.0)) * (hi - lo)

    if surface.startswith("estimate"):
        assume(bounds)
        i = draw(st.sampled_from(sorted(bounds)))
        x[i] = bounds[i][0] if surface.endswith("lower") else bounds[i][1]
        return t, x, p
    if surface == "random":
        return t, x, p
    key = surface[0]
    eps_index = _parameter_index(loop, "epsilon")
    if key == "s":
        if surface == "s=0" or eps_index is None:
            target = 0.0
        else:
            eps = p[eps_index]
            target = {"s=+eps": eps, "s=-eps": -eps}.get(surface, eps * (1 + draw(st.floats(-1e-9, 1e-9))))
    else:
        b_r, b_l = p[_parameter_index(loop, "b_r")], p[_parameter_index(loop, "b_l")]
        target = {"v=b_r": b_r, "v=b_l": b_l}.get(surface, b_r * (1 + draw(st.floats(-1e-9, 1e-9))))
    x = _onto_surface(newton[key], t, x, p, target, frozen=set(bounds))
    assume(x is not None)
    assume(abs(float(newton[key](t, x, p)[0]) - target) <= 1e-10 * (1 + abs(target)))
    return t, x, p


def _onto_surface(function, t, x, p, target, *, frozen):
    """Move the coordinate (outside ``frozen``) that ``g`` depends on most until ``g = target``.

    ``g`` is piecewise smooth with kinks (``sat``) where Newton's method cycles, so the root is
    bracketed first and then bisected down to adjacent doubles.
    """
    _value, gradient = (np.asarray(a).ravel() for a in function(t, x, p))
    free = [i for i in range(len(x)) if i not in frozen]
    i = max(free, key=lambda k: abs(gradient[k]))
    if gradient[i] == 0:
        return None

    def offset(a):
        moved = x.copy()
        moved[i] = a
        return float(function(t, moved, p)[0]) - target

    low = x[i]
    f_low = offset(low)
    step = -f_low / gradient[i]
    for _ in range(60):
        high = low + step
        f_high = offset(high)
        if np.sign(f_high) != np.sign(f_low):
            break
        step *= 2
    else:
        return None
    for _ in range(200):
        middle = 0.5 * (low + high)
        if middle in (low, high):
            break
        f_middle = offset(middle)
        if f_middle == 0:
            low = high = middle
            break
        if np.sign(f_middle) == np.sign(f_low):
            low, f_low = middle, f_middle
        else:
            high = middle
    moved = x.copy()
    moved[i] = low if abs(offset(low)) <= abs(offset(high)) else high
    return moved


def disagreeing(actual, expected, *, sensitivity=0.0, rtol=RTOL) -> np.ndarray:
    """Indices where ``actual`` and ``expected`` differ by more than ``rtol (1 + |expected| + sensitivity)``."""
    actual, expected = np.asarray(actual, dtype=float).ravel(), np.asarray(expected, dtype=float).ravel()
    if actual.shape != expected.shape:
        raise AssertionError(f"shapes differ: {actual.shape} vs {expected.shape}")
    scale = 1.0 + np.abs(expected) + np.asarray(sensitivity, dtype=float).ravel()
    return np.flatnonzero(~(np.abs(actual - expected) <= rtol * scale))


def assert_agree(actual, expected, *, what, sensitivity=0.0, rtol=RTOL, allowed=()):
    bad = [i for i in disagreeing(actual, expected, sensitivity=sensitivity, rtol=rtol) if i not in allowed]
    actual, expected = np.asarray(actual, dtype=float).ravel(), np.asarray(expected, dtype=float).ravel()
    assert not bad, (f"{what}: entries {bad} differ: got {actual[bad].tolist()}, "
                     f"expected {expected[bad].tolist()}")


def _vector(value) -> np.ndarray:
    return np.asarray(value, dtype=float).ravel()


def check_point(loop, functions, reference, sensitivity, t, x, p, *, compiled=None):
    for kind in ("rhs", "outputs", "controller", "adaptation", "observer"):
        function = getattr(functions, kind)
        if function is None:
            continue
        in_memory_value = _vector(function(t, x, p))
        # On a kink (the dead-zone edge, the boundary-layer edge) the derivative of one side is not
        # enough: take the larger bound of both sides, 1e-9 away in the state.
        sides = (1 + 1e-9, 1 - 1e-9)
        bound = np.max([_vector(sensitivity[kind](t, x * factor, p)) for factor in (1.0, *sides)], axis=0)
        expected = reference(kind, t, x, p)
        # On a jump (sgn(s_eps) at |s| = eps, a projection edge) rounding the point may pick either
        # side: an entry that misses the value at the point must then match the value 1e-12 away
        # (relative, in the state) on one side, within ten times the tolerance.
        at_jump = set()
        for i in disagreeing(in_memory_value, expected, sensitivity=bound):
            for factor in (1 + 1e-12, 1 - 1e-12):
                side = reference(kind, t, x * factor, p)
                if not disagreeing(in_memory_value[i:i + 1], side[i:i + 1], sensitivity=bound[i:i + 1],
                                   rtol=10 * RTOL).size:
                    at_jump.add(i)
        assert_agree(in_memory_value, expected, what=f"{loop.name} {kind} CasADi vs sympy", sensitivity=bound,
                     allowed=at_jump)
        if compiled is not None:
            compiled_value = _vector(getattr(compiled, kind)(t, x, p))
            assert_agree(compiled_value, in_memory_value, what=f"{loop.name} {kind} compiled C vs CasADi")
    v = float(functions.controller(t, x, p))
    b_r = p[_parameter_index(loop, "b_r")]
    b_l = p[_parameter_index(loop, "b_l")]
    for command in (v, b_r, b_l, math.nextafter(b_r, -math.inf), math.nextafter(b_l, math.inf)):
        assert_agree(float(functions.dead_zone(command, p)), reference.dead_zone(command, p),
                     what=f"{loop.name} dead zone at v={command!r}")
        if compiled is not None:
            assert float(compiled.dead_zone(command, p)) == float(functions.dead_zone(command, p))
    if compiled is not None:
        assert_agree(_vector(compiled.rk4_step(t, x, p, 1e-3)), _vector(functions.rk4_step(t, x, p, 1e-3)),
                     what=f"{loop.name} rk4_step compiled C vs CasADi")


def _cases() -> list:
    """(derivation, surface) pairs: the projection edges only where the loop projects an estimate."""
    cases = []
    for case in bundled_cases():
        name, projects = case.name, bool(case.loop.projection)
        cases += [(name, surface) for surface in SURFACES if projects or not surface.startswith("estimate")]
    return cases


CASES = _cases()


@pytest.mark.property
@pytest.mark.parametrize("name, surface", CASES)
def test_casadi_matches_sympy(name, surface, closed_loops, in_memory, references, sensitivities,
                              surface_functions):
    loop = closed_loops[name]

    @given(point=points(loop=loop, newton=surface_functions[name], surface=surface))
    def check(point):
        check_point(loop, in_memory[name], references[name], sensitivities[name], *point)

    check()


@pytest.mark.compiled
@pytest.mark.property
@pytest.mark.parametrize("name", bundled_names())
def test_compiled_c_matches_casadi_and_sympy(name, closed_loops, in_memory, compiled, references,
                                             sensitivities, surface_functions):
    loop = closed_loops[name]
    surfaces = [surface for case, surface in CASES if case == name]

    @given(data=st.data())
    def check(data):
        surface = data.draw(st.sampled_from(surfaces), label="surface")
        point = data.draw(points(loop=loop, newton=surface_functions[name], surface=surface), label="point")
        check_point(loop, in_memory[name], references[name], sensitivities[name], *point,
                    compiled=compiled[name])

    check()
