"""Rigorous enclosures (python-flint's arb balls) of sympy expressions, and a branch-and-bound on boxes.

Notes
-----
:class:`ArbPrinter` is a sympy printer that builds an arb ball for an expression over a box (each
symbol an interval with exact rational ends): the ball holds every value the expression takes
there, whatever the rounding (arb's arithmetic is outward rounded). Relations are decided
three-valued: ``True`` (holds at every point of the box), ``False`` (at none) or ``None``. A ball
that is not finite (a pole, ``log`` of a ball reaching 0) decides nothing.

:func:`decide_on_boxes` proves ``residual <= 0`` on the box the hypotheses bound
(:func:`premise_box`), box by box: a box is *proved* when the residual's enclosure is ``<= 0``, or
*outside* when a hypothesis is false on all of it, or by the mean-value form (:class:`MeanValueForm`,
tight near a maximum), or by the second-order Taylor form at a point
where the residual touches zero (:class:`TaylorForm`): plain enclosures cannot prove ``-x^2 <= 0`` on
a box around 0 (the overestimate is of the order of the box), the Taylor form can. A box that is
none of these is split at the midpoint of its widest side (relative to the first box). At each
box's midpoint, a rational point, the hypotheses and the residual are enclosed: hypotheses true
and the residual's ball ``> 0`` is a counterexample, proved so by the enclosure. Budgets (boxes,
seconds, the smallest width) end the search ``unknown`` with the unresolved boxes, never ``proved``.
Every proved and unresolved box is kept as data (:class:`BoxRecord`) for the verdict record.
"""

from __future__ import annotations

import functools
import time
from collections import deque
from contextlib import contextmanager
from dataclasses import dataclass, field
from fractions import Fraction

import sympy as sp
from flint import arb, ctx, fmpq
from sympy.printing.printer import Printer

from dzsym.derive.derivation import exact_float
from dzsym.model.filtered_error import sat
from dzsym.model.semantics import HEAVISIDE_AT_ZERO, SAT_LIMIT, SIGN_AT_ZERO, sign_assumptions

__all__ = [
    "ArbPrinter",
    "BoxDecision",
    "BoxRecord",
    "TaylorForm",
    "decide",
    "decide_on_boxes",
    "enclose",
    "integer_power",
    "interval",
    "point_decides",
    "point_enclosure",
    "polycarpou_ioannou_supremum",
    "premise_box",
    "show",
]

_NONSMOOTH = (sp.Abs, sp.sign, sat, sp.Heaviside, sp.Piecewise, sp.Min, sp.Max)


def _rational(value) -> fmpq:
    value = Fraction(value)
    return fmpq(value.numerator, value.denominator)


def interval(low, high) -> arb:
    """The arb ball holding ``[low, high]`` (exact rationals; the ball may be a little wider)."""
    low, high = arb(_rational(low)), arb(_rational(high))
    return low if low == high and low.is_exact() else arb.union(low, high)


def _hull(a: arb, b: arb) -> arb:
    return arb.union(a, b)


def _repeated(value: arb, k: int) -> arb:
    result = arb(1)
    for _ in range(k):
        result *= value
    return result


def integer_power(value: arb, k: int) -> arb:
    """``value**k`` for ``k >= 0`` from the ends of the ball (monotone for odd ``k``, in ``|value|`` for even):
    ``x**2`` on ``[-1, 1]`` is ``[0, 1]``, and arb's own power is nan for a ball holding negatives."""
    if k == 0:
        return arb(1)
    if k == 1 or not value.is_finite():
        return value
    if k % 2 == 0:
        return _hull(_repeated(value.abs_lower(), k), _repeated(value.abs_upper(), k))
    return _hull(_repeated(value.lower(), k), _repeated(value.upper(), k))


def ends(value: arb) -> tuple:
    """``(low, high)``: exact rationals (text) around a ball, from arb's decimal midpoint and radius."""
    if not value.is_finite():
        return ("nan", "nan")
    mid, rad, exponent = value.mid_rad_10exp()
    scale = Fraction(10) ** int(exponent)
    return (str((int(mid) - int(rad)) * scale), str((int(mid) + int(rad)) * scale))


def show(value: arb) -> str:
    """``"[low, high]"``: decimal ends (exact, from arb's own decimal midpoint and radius) of a ball."""
    if not value.is_finite():
        return "[nan]"
    mid, rad, exponent = value.mid_rad_10exp()
    scale = Fraction(10) ** int(exponent)
    low, high = (int(mid) - int(rad)) * scale, (int(mid) + int(rad)) * scale
    return f"[{float(low):.6g}, {float(high):.6g}]" if (low, high) != (0, 0) else "[0, 0]"


class ArbPrinter(Printer):
    """sympy expressions to arb balls over a box ``{symbol: arb}``; relations to ``True/False/None``."""

    printmethod = "_dzsym_arb"

    def __init__(self, box: dict, *, partial: bool = False):
        super().__init__()
        self.box = box
        #: Over a box, a root encloses its values where it is defined (its argument's nonnegative part):
        #: arb's balls cannot hold a box [0, w] without reaching below 0, and a claim is decided where it
        #: is defined. At a point (``partial=False``) the argument must be provably in the domain.
        self.partial = partial

    def _root_argument(self, value):
        """``value`` when it is provably ``>= 0``; over a box its nonnegative part when it reaches ``>= 0``;
        else ``None`` (undefined)."""
        if value >= 0:
            return value
        if self.partial and value.is_finite() and not value < 0:
            return value.nonnegative_part()
        return None

    def emptyPrinter(self, expr):
        raise TypeError(f"no enclosure for {type(expr).__name__} ({expr})")

    def __call__(self, expr):
        return self._print(expr)

    # -- numbers and symbols
    def _print_Symbol(self, expr):
        return self.box[expr]

    def _print_Dummy(self, expr):
        return self.box[expr]

    def _print_Rational(self, expr):
        return arb(fmpq(int(expr.p), int(expr.q)))

    def _print_Integer(self, expr):
        return arb(int(expr))

    def _print_Float(self, expr):
        value = exact_float(expr)
        return arb(fmpq(int(value.p), int(value.q)))

    def _print_Pi(self, expr):
        return arb.pi()

    def _print_Exp1(self, expr):
        return arb(1).exp()

    # -- arithmetic
    def _print_Add(self, expr):
        total = arb(0)
        for arg in expr.args:
            total += self._print(arg)
        return total

    def _print_Mul(self, expr):
        # Equal factors as one power: x*x on [-1, 1] is [0, 1], not [-1, 1].
        product = arb(1)
        for base, exponent in expr.as_powers_dict().items():
            if base is sp.E:  # exp(a) is E**a here
                product *= self._print(exponent).exp()
                continue
            product *= self._print(sp.Pow(base, exponent, evaluate=False) if exponent != 1 else base)
        return product

    def _print_Pow(self, expr):
        base, exponent = expr.args
        if base is sp.E:
            return self._print(exponent).exp()
        value = self._print(base)
        if exponent.is_Integer:
            k = int(exponent)
            if k >= 0:
                return integer_power(value, k)
            if value.contains(0):
                return arb.nan()
            return arb(1) / integer_power(value, -k)
        if exponent.is_Rational and not exponent.is_Integer:
            value = self._root_argument(value)
            if value is None:
                return arb.nan()
        if exponent == sp.S.Half:
            return value.sqrt()
        if exponent.is_Rational:
            p, q = int(exponent.p), int(exponent.q)
            if p < 0 and value.contains(0):
                return arb.nan()
            root = value.sqrt() if q == 2 else (value.log() / q).exp() if value > 0 else \
                _hull(arb(0), (value.upper().log() / q).exp())
            return integer_power(root, p) if p > 0 else arb(1) / integer_power(root, -p)
        if exponent.is_number:
            return (self._print(exponent) * value.log()).exp() if value > 0 else arb.nan()
        raise TypeError(f"no enclosure for the power {expr}")

    # -- smooth functions
    def _print_sin(self, expr):
        return self._print(expr.args[0]).sin()

    def _print_cos(self, expr):
        return self._print(expr.args[0]).cos()

    def _print_tan(self, expr):
        value = self._print(expr.args[0])
        return value.tan() if value.cos() != 0 else arb.nan()

    # Increasing functions from the ends of the ball: tight, where arb's own wide-ball bounds may be nan.
    def _increasing(self, expr, method):
        value = self._print(expr.args[0])
        if not value.is_finite():
            return arb.nan()
        return _hull(getattr(value.lower(), method)(), getattr(value.upper(), method)())

    def _print_exp(self, expr):
        return self._increasing(expr, "exp")

    def _print_log(self, expr):
        value = self._print(expr.args[0])
        return self._increasing(expr, "log") if value > 0 else arb.nan()

    def _print_tanh(self, expr):
        return self._increasing(expr, "tanh")

    def _print_atan(self, expr):
        return self._increasing(expr, "atan")

    # -- nonsmooth functions (dzsym.model.semantics)
    def _print_Abs(self, expr):
        return abs(self._print(expr.args[0]))

    def _three_way(self, value, positive, negative, zero):
        if value > 0:
            return positive
        if value < 0:
            return negative
        if value == 0:
            return zero
        options = [zero]
        if not value <= 0:
            options.append(positive)
        if not value >= 0:
            options.append(negative)
        result = options[0]
        for option in options[1:]:
            result = _hull(result, option)
        return result

    def _print_sign(self, expr):
        return self._three_way(self._print(expr.args[0]), arb(1), arb(-1), arb(_sympy_arb(SIGN_AT_ZERO)))

    def _print_Heaviside(self, expr):
        at_zero = expr.args[1] if len(expr.args) > 1 else HEAVISIDE_AT_ZERO
        return self._three_way(self._print(expr.args[0]), arb(1), arb(0), self._print(sp.sympify(at_zero)))

    def _print_sat(self, expr):
        limit = arb(_sympy_arb(SAT_LIMIT))
        return self._print(expr.args[0]).max(-limit).min(limit)

    def _print_Min(self, expr):
        return functools.reduce(lambda low, value: low.min(value), (self._print(a) for a in expr.args))

    def _print_Max(self, expr):
        return functools.reduce(lambda high, value: high.max(value), (self._print(a) for a in expr.args))

    def _print_Piecewise(self, expr):
        result = None
        for piece in expr.args:
            holds = self._print(piece.cond)
            if holds is False:
                continue
            value = self._print(piece.expr)
            result = value if result is None else _hull(result, value)
            if holds is True:
                return result
        return arb.nan() if result is None else result

    # -- relations, three-valued
    def _difference(self, expr):
        return self._print(expr.lhs) - self._print(expr.rhs)

    def _print_StrictLessThan(self, expr):
        d = self._difference(expr)
        return True if d < 0 else (False if d >= 0 else None)

    def _print_LessThan(self, expr):
        d = self._difference(expr)
        return True if d <= 0 else (False if d > 0 else None)

    def _print_StrictGreaterThan(self, expr):
        d = self._difference(expr)
        return True if d > 0 else (False if d <= 0 else None)

    def _print_GreaterThan(self, expr):
        d = self._difference(expr)
        return True if d >= 0 else (False if d < 0 else None)

    def _print_Equality(self, expr):
        d = self._difference(expr)
        return True if d == 0 else (False if d != 0 else None)

    def _print_Unequality(self, expr):
        d = self._difference(expr)
        return True if d != 0 else (False if d == 0 else None)

    def _print_BooleanTrue(self, expr):
        return True

    def _print_BooleanFalse(self, expr):
        return False

    def _print_And(self, expr):
        values = [self._print(a) for a in expr.args]
        if any(v is False for v in values):
            return False
        return True if all(v is True for v in values) else None

    def _print_Or(self, expr):
        values = [self._print(a) for a in expr.args]
        if any(v is True for v in values):
            return True
        return False if all(v is False for v in values) else None

    def _print_Not(self, expr):
        value = self._print(expr.args[0])
        return None if value is None else not value


def _sympy_arb(value) -> fmpq:
    value = sp.Rational(value)
    return fmpq(int(value.p), int(value.q))


def enclose(expr, box: dict, *, partial: bool = False) -> arb:
    """A ball holding every value of ``expr`` on ``box`` (``{symbol: arb}``); nan where undefined.

    ``partial``: the values at the points of the box where ``expr`` is defined (a root whose argument is
    negative on part of the box), as the branch and bound decides a claim where it is defined.
    """
    return ArbPrinter(box, partial=partial)(sp.sympify(expr))


def decide(relation, box: dict, *, partial: bool = False):
    """``True`` (holds on all of ``box``), ``False`` (on none of it) or ``None`` (undecided)."""
    return ArbPrinter(box, partial=partial)(sp.sympify(relation))


@contextmanager
def _point_box(point: dict, bits: int):
    """The box of arb balls at an exact rational point, under ``bits`` bits of precision while it is used."""
    saved = ctx.prec
    ctx.prec = bits
    try:
        yield {s: arb(_rational(Fraction(str(v)) if isinstance(v, sp.Rational) else v)) for s, v in point.items()}
    finally:
        ctx.prec = saved


def point_enclosure(expr, point: dict, *, bits: int = 128) -> arb:
    """``expr`` enclosed at an exact rational point, computed with ``bits`` bits of precision."""
    with _point_box(point, bits) as box:
        return enclose(expr, box)


def point_decides(relation, point: dict, *, bits: int = 128):
    """:func:`decide` at an exact rational point, with ``bits`` bits of precision."""
    with _point_box(point, bits) as box:
        return decide(relation, box)


def polycarpou_ioannou_supremum() -> arb:
    """An arb ball holding ``sup_a |a| - a tanh a = W(1/e)`` (Lambert's W at ``1/e``; :mod:`dzsym.model.smooth`)."""
    return (arb(1) / arb(1).exp()).lambertw()


# -- the box the premises bound ------------------------------------------------------------------
def _numeric(expr, direction: int):
    """A rational bound for the number ``expr``: itself when rational, else rounded outward (``direction``
    +1 up, -1 down: the box must hold the premises' set, so an upper bound ``pi/2`` becomes 1.570797)."""
    expr = sp.sympify(expr)
    if not (expr.is_number and expr.is_extended_real):
        return None
    if expr.is_Rational:
        return Fraction(int(expr.p), int(expr.q))
    if expr.is_Float:
        return Fraction(str(exact_float(expr)))
    if not expr.is_finite:
        return None
    ball = enclose(expr, {})
    if not ball.is_finite():
        return None
    end = ball.upper() if direction > 0 else ball.lower()
    scaled = end * 10**6
    rounded = scaled.ceil() if direction > 0 else scaled.floor()
    return Fraction(int(rounded.unique_fmpz()), 10**6)


def _bounds_from(relation, found: dict) -> None:
    """Record ``symbol <= c``, ``symbol >= c`` and ``|symbol| <= c`` read off one conjunct."""
    if isinstance(relation, sp.And):
        for arg in relation.args:
            _bounds_from(arg, found)
        return
    if not isinstance(relation, (sp.LessThan, sp.StrictLessThan, sp.GreaterThan, sp.StrictGreaterThan)):
        return
    lhs, rhs = relation.lhs, relation.rhs
    if isinstance(relation, (sp.GreaterThan, sp.StrictGreaterThan)):
        lhs, rhs = rhs, lhs  # now lhs <= rhs
    high, low = _numeric(rhs, +1), _numeric(lhs, -1)
    if isinstance(lhs, sp.Symbol) and high is not None:
        found.setdefault(lhs, [None, None])
        found[lhs][1] = high if found[lhs][1] is None else min(found[lhs][1], high)
    if isinstance(rhs, sp.Symbol) and low is not None:
        found.setdefault(rhs, [None, None])
        found[rhs][0] = low if found[rhs][0] is None else max(found[rhs][0], low)
    if isinstance(lhs, sp.Abs) and isinstance(lhs.args[0], sp.Symbol) and high is not None:
        symbol = lhs.args[0]
        found.setdefault(symbol, [None, None])
        found[symbol][1] = high if found[symbol][1] is None else min(found[symbol][1], high)
        found[symbol][0] = -high if found[symbol][0] is None else max(found[symbol][0], -high)


def premise_box(symbols, relations) -> tuple:
    """``(box, unbounded)``: the closed box ``{symbol: (low, high)}`` the relations and sign assumptions
    bound every symbol to (a superset of the premises), and the symbols left unbounded."""
    found: dict = {}
    for relation in relations:
        _bounds_from(sp.sympify(relation), found)
    box, unbounded = {}, []
    for symbol in sorted(symbols, key=str):
        low, high = found.get(symbol, [None, None])
        facts = sign_assumptions(symbol)
        if "zero" in facts:
            low, high = Fraction(0), Fraction(0)
        if facts and ("positive" in facts or "nonnegative" in facts):
            low = Fraction(0) if low is None else max(low, Fraction(0))
        if facts and ("negative" in facts or "nonpositive" in facts):
            high = Fraction(0) if high is None else min(high, Fraction(0))
        if low is None or high is None:
            unbounded.append(symbol)
        else:
            box[symbol] = (low, high)
    return box, unbounded


# -- the Taylor form at a touching point ------------------------------------------------------------
@dataclass
class TaylorForm:
    """``R(z, p) <= R(0, p) + sum_i (H_ii + sum_j |H_ij|) z_i^2`` for ``z`` in a box around ``z = 0``.

    For the variables ``z`` whose box holds 0 and where the gradient of ``R`` in ``z`` vanishes
    identically at ``z = 0`` (for every value of the other variables ``p``), Taylor's theorem with the
    Lagrange remainder gives ``R(z, p) = R(0, p) + z^T H(xi) z / 2``, with ``xi`` on the segment,
    inside the box; ``|z_i z_j| <= (z_i^2 + z_j^2)/2`` bounds the cross terms. So ``R <= 0`` on the box
    when ``R(0, p) <= 0`` there and every row ``H_ii + sum_{j != i} |H_ij|`` is ``<= 0`` (enclosures).
    """

    residual: sp.Expr
    _cache: dict = field(default_factory=dict)

    def _expansion(self, variables: frozenset):
        if variables not in self._cache:
            chosen = set(variables)
            while True:  # the variables whose gradient vanishes at z = 0, for the set chosen so far
                zero = {z: 0 for z in chosen}
                kept = {z for z in chosen if sp.expand(sp.diff(self.residual, z).xreplace(zero)) == 0}
                if kept == chosen:
                    break
                chosen = kept
            if not chosen:
                self._cache[variables] = None
            else:
                order = sorted(chosen, key=str)
                hessian = [[sp.diff(self.residual, a, b) for b in order] for a in order]
                self._cache[variables] = (order, self.residual.xreplace({z: 0 for z in order}), hessian)
        return self._cache[variables]

    def proves(self, box: dict, arb_box: dict) -> bool:
        if any(self.residual.has(f) for f in _NONSMOOTH):
            return False
        try:
            return self._proves(box, arb_box)
        except TypeError:  # a derivative with a node no enclosure takes: the form does not apply
            return False

    def _proves(self, box: dict, arb_box: dict) -> bool:
        holding_zero = frozenset(s for s, (low, high) in box.items() if low <= 0 <= high and low < high)
        expansion = self._expansion(holding_zero)
        if expansion is None:
            return False
        order, at_zero, hessian = expansion
        base = enclose(at_zero, arb_box, partial=True)
        if not (base.is_finite() and base <= 0):
            return False
        for i in range(len(order)):
            row = enclose(hessian[i][i], arb_box, partial=True)
            for j in range(len(order)):
                if j != i:
                    row += abs(enclose(hessian[i][j], arb_box, partial=True))
            if not (row.is_finite() and row <= 0):
                return False
        return True


@dataclass
class MeanValueForm:
    """``R(B) in R(c) + sum_i dR/dx_i(B) (B_i - c_i)`` with ``c`` the box's midpoint (the mean value theorem;
    Lebourg's for ``Abs``, whose derivative ``sign`` encloses ``[-1, 1]`` at 0). Its overestimate shrinks
    with the square of the box near a maximum, where the plain enclosure's shrinks only linearly; ``None``
    for residuals with other nonsmooth functions (their derivatives are not enclosed)."""

    residual: sp.Expr
    _gradient: dict | None = None

    def __post_init__(self):
        if not any(self.residual.has(f) for f in _NONSMOOTH if f is not sp.Abs):
            self._gradient = {s: sp.diff(self.residual, s) for s in self.residual.free_symbols}

    def enclose(self, bounds: dict, arb_box: dict) -> arb | None:
        if self._gradient is None:
            return None
        middle = _midpoint(bounds)
        try:
            total = enclose(self.residual, {s: arb(_rational(v)) for s, v in middle.items()})
            for symbol, derivative in self._gradient.items():
                low, high = bounds[symbol]
                if low == high:
                    continue
                total += enclose(derivative, arb_box, partial=True) * (arb_box[symbol] - arb(_rational(middle[symbol])))
        except TypeError:  # a derivative with a node no enclosure takes: the form does not apply
            return None
        return total if total.is_finite() else None


# -- branch and bound ------------------------------------------------------------------------------
@dataclass(frozen=True)
class BoxRecord:
    """One box and how it was decided: ``bounds`` ``{name: (low, high)}`` as exact rationals (text),
    ``how`` (``enclosure``, ``mean-value form``, ``Taylor form at 0``, ``outside the hypotheses``,
    ``unresolved``) and the
    residual's enclosure there (``enclosure`` rounded for reading, ``ends`` its exact rational ends, both
    empty where the box was decided otherwise)."""

    bounds: dict
    how: str
    enclosure: str = ""
    ends: tuple = ()

    def as_dict(self) -> dict:
        return {"bounds": {k: list(v) for k, v in self.bounds.items()}, "how": self.how, "enclosure": self.enclosure,
                "ends": list(self.ends)}


@dataclass(frozen=True)
class BoxDecision:
    """What :func:`decide_on_boxes` found: ``verdict`` (proved, refuted, unknown), the reason, the proved
    and unresolved boxes, the counterexample (exact rationals) and the residual's ball there."""

    verdict: str
    reason: str
    proved: tuple = ()
    unresolved: tuple = ()
    point: dict | None = None
    value: str = ""
    boxes: int = 0
    seconds: float = 0.0

    def summary(self) -> str:
        counts: dict = {}
        for record in self.proved:
            counts[record.how] = counts.get(record.how, 0) + 1
        parts = ", ".join(f"{n} by {how}" for how, n in sorted(counts.items()))
        return f"{self.boxes} boxes ({parts or 'none proved'})"

    def as_dict(self) -> dict:
        return {"verdict": self.verdict, "reason": self.reason, "boxes": self.boxes,
                "seconds": round(self.seconds, 4), "proved": [b.as_dict() for b in self.proved],
                "unresolved": [b.as_dict() for b in self.unresolved],
                "counterexample": None if self.point is None else {str(k): str(v) for k, v in self.point.items()},
                "residual_at_counterexample": self.value}


def _text(bounds: dict) -> dict:
    return {str(s): (str(low), str(high)) for s, (low, high) in sorted(bounds.items(), key=lambda i: str(i[0]))}


def _arb_box(bounds: dict) -> dict:
    return {s: interval(low, high) for s, (low, high) in bounds.items()}


def _midpoint(bounds: dict) -> dict:
    return {s: (low + high) / 2 for s, (low, high) in bounds.items()}


def _short(value: Fraction, low: Fraction, high: Fraction) -> Fraction:
    """A short rational in ``[low, high]`` near ``value`` (a readable counterexample)."""
    for digits in range(12):
        candidate = Fraction(round(value * 10**digits), 10**digits)
        if low <= candidate <= high:
            return candidate
    return value


def decide_on_boxes(residual, relations, box: dict, *, max_boxes: int = 4000, seconds: float = 20.0,
                    min_width: Fraction = Fraction(1, 10**9), keep: int | None = None) -> BoxDecision:
    """Prove ``residual <= 0`` wherever every relation holds, on ``box`` (``{symbol: (low, high)}``),
    or find a point where it fails; see the module notes.

    Symbols of ``box`` with ``low == high`` are fixed. Every proved box is kept as a record (a proof
    certificate can be written from them), or the first ``keep``; :attr:`BoxDecision.boxes` counts all.
    """
    started = time.perf_counter()
    keep = max_boxes if keep is None else keep
    residual = sp.sympify(residual)
    relations = [sp.sympify(r) for r in relations]
    widths = {s: high - low for s, (low, high) in box.items()}
    taylor = TaylorForm(residual)
    mean_value = MeanValueForm(residual)
    pending = deque([dict(box)])
    proved, unresolved, counted = [], [], {}
    boxes = 0

    def record(bounds, how, value=None):
        counted[how] = counted.get(how, 0) + 1
        if len(proved) < keep:
            proved.append(BoxRecord(_text(bounds), how, "" if value is None else show(value),
                                    () if value is None else ends(value)))

    while pending:
        if boxes >= max_boxes or time.perf_counter() - started > seconds:
            why = f"{max_boxes} boxes" if boxes >= max_boxes else f"{seconds:g} s"
            unresolved += [BoxRecord(_text(b), "unresolved") for b in pending]
            return BoxDecision("unknown", f"branch and bound stopped at its budget ({why}) with "
                               f"{len(unresolved)} box(es) unresolved", tuple(proved), tuple(unresolved[:keep]),
                               boxes=boxes, seconds=time.perf_counter() - started)
        bounds = pending.popleft()
        boxes += 1
        ball = _arb_box(bounds)
        holds = [decide(r, ball, partial=True) for r in relations]
        if any(h is False for h in holds):
            record(bounds, "outside the hypotheses")
            continue
        value = enclose(residual, ball, partial=True)
        if value.is_finite() and value <= 0:
            record(bounds, "enclosure", value)
            continue
        centered = mean_value.enclose(bounds, ball)
        if centered is not None and centered <= 0:
            record(bounds, "mean-value form", centered)
            continue
        middle = _midpoint(bounds)
        middle = {s: _short(v, *bounds[s]) for s, v in middle.items()}
        at_middle = point_enclosure(residual, middle)
        if at_middle.is_finite() and at_middle > 0 and all(point_decides(r, middle) is True for r in relations):
            return BoxDecision("refuted", "a box's midpoint where the hypotheses hold and the residual's "
                               "enclosure is > 0", tuple(proved), point=middle, value=show(at_middle),
                               boxes=boxes, seconds=time.perf_counter() - started)
        if taylor.proves(bounds, ball):
            record(bounds, "Taylor form at 0")
            continue
        splittable = [s for s in bounds if widths[s] > 0 and bounds[s][1] - bounds[s][0] > min_width * widths[s]]
        if not splittable:
            unresolved.append(BoxRecord(_text(bounds), "unresolved", show(value)))
            continue
        widest = max(splittable, key=lambda s: ((bounds[s][1] - bounds[s][0]) / widths[s], str(s)))
        low, high = bounds[widest]
        half = (low + high) / 2
        pending.append({**bounds, widest: (low, half)})
        pending.append({**bounds, widest: (half, high)})
    elapsed = time.perf_counter() - started
    if unresolved:
        return BoxDecision("unknown", f"{len(unresolved)} box(es) too small to split were not decided "
                           "(the residual may touch 0 where no Taylor form applies)", tuple(proved),
                           tuple(unresolved[:keep]), boxes=boxes, seconds=elapsed)
    summary = ", ".join(f"{n} by {how}" for how, n in sorted(counted.items()))
    return BoxDecision("proved", f"every box proved: {summary}", tuple(proved), boxes=boxes, seconds=elapsed)
