"""The certificate checker: a claim's proof re-checked from the law alone, with exact rational arithmetic.

Notes
-----
A certificate (docs/CERTIFICATES.md, format ``dzsym-certificate`` version 1) is a JSON tree. The checker
trusts the derivation it is given and sympy's exact arithmetic (``expand``, ``together``, ``cancel``
over the rationals); it imports no solver and no floating point. It

1. re-derives ``V' = sum_i dV/dx_i x_i'`` from the derivation's ``V`` and rates and forms the claim's
   residual ``R = V' - W`` and premises (the hypotheses it keeps, each relation turned into
   ``g >= 0``, ``g > 0`` or ``g == 0``; a relation it cannot read as one, such as an ``Or``, is dropped,
   which only weakens what may be used);
2. applies the change of coordinates the certificate declares, solving for the replaced variables
   itself (the solution must be unique) and keeping their sign assumptions as premises;
3. walks the tree: a ``split`` node names a ``sat``, ``sign``, ``Heaviside``, ``Piecewise`` or ``Abs``
   of the residual or of a premise; the checker computes the pieces itself (its own table, which covers
   the real line) and needs one branch per piece, so the regions cover the claim's whole domain;
4. at each leaf rebuilds the region's residual and premises, compares them with those the certificate
   states, and checks the leaf: ``sign`` (``-R >= 0`` after substitutions, with optional Gram blocks),
   ``infeasible`` (a premise violated after substitutions) or ``empty`` (a piece whose condition is
   false); a ``solver`` leaf rests on a solver's word and is counted, never accepted.

A substitution ``{"premise": P, "solve_for": y, "slack": t}`` reads premise ``g >= 0`` (or ``> 0``) as
``g = t`` with a fresh ``t >= 0`` (``> 0``), solves that for ``y`` (``g`` must be linear in ``y`` with a
coefficient of evident sign) and substitutes everywhere; ``y``'s own sign assumption becomes a premise.
Every point of the region maps to a point of the new variables, so what holds for every value of those
holds on the region. *Evident sign*: after ``together``, numerator and denominator are sums of terms
whose signs follow from the sign assumptions alone (rational coefficient, even powers, positive symbols).
A Gram block ``(z, G)`` is ``z^T G z``; ``G`` must be symmetric and PSD by an exact LDL^T whose pivots
have evident sign (those divided by strictly positive).
"""

from __future__ import annotations

import json
import keyword
import re
from dataclasses import dataclass
from pathlib import Path

import sympy as sp
from sympy.parsing.sympy_parser import parse_expr

from dzsym.errors import DzsymError
from dzsym.model.filtered_error import sat

__all__ = [
    "FORMAT",
    "VERSION",
    "CertificateError",
    "CheckResult",
    "LeafResult",
    "Reader",
    "Rejected",
    "apply_coordinates",
    "apply_state",
    "check_certificate",
    "check_directory",
    "claim_statement",
    "evident_sign",
    "gram_value",
    "multiply_premise",
    "normalise",
    "pieces_of",
    "premise_text",
    "solve_premise",
    "substitute_premise",
]

FORMAT = "dzsym-certificate"
VERSION = 1
_FUNCTIONS = {"Abs": sp.Abs, "sat": sat, "sign": sp.sign, "Heaviside": sp.Heaviside, "Min": sp.Min,
              "Max": sp.Max, "Piecewise": sp.Piecewise, "And": sp.And, "Or": sp.Or, "Not": sp.Not}
#: The truth values, as a ``Piecewise``'s otherwise-branch writes them (``(0, True)``): Python's own literals.
_LITERALS = {"True", "False"}
_TEXT = re.compile(r"^[A-Za-z0-9_ +\-*/(),<>=!]*$")
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class CertificateError(DzsymError, ValueError):
    """A certificate that is not well formed (not JSON, another format or version, a bad field)."""


class Rejected(Exception):
    """A leaf or a node that does not check: ``str`` is the reason."""


@dataclass(frozen=True)
class LeafResult:
    """One region of the tree: its conditions, the certificate's kind, whether it checks and why not."""

    conditions: str
    kind: str
    accepted: bool
    reason: str = ""


@dataclass(frozen=True)
class CheckResult:
    """A certificate's check: ``accepted`` when the tree covers the domain and every leaf but ``solver`` ones checks."""

    claim: str
    derivation: str
    accepted: bool
    leaves: tuple
    reason: str = ""

    @property
    def certified(self) -> int:
        return sum(leaf.accepted for leaf in self.leaves)

    @property
    def solver_word(self) -> int:
        return sum(leaf.kind == "solver" for leaf in self.leaves)


# -- the claim as a polynomial statement ------------------------------------------------------------
def claim_statement(derivation, claim):
    """``(R, premises)``: the residual ``V' - W`` (re-derived here) and the premises ``[(g, op)]``."""
    rate = sp.S.Zero
    for state, state_rate in derivation.dynamics.items():
        rate += sp.diff(derivation.lyapunov, state) * state_rate
    lhs = rate if claim.lhs is None else claim.lhs
    kept = [h for h in derivation.hypotheses if h.name not in set(claim.without)] + list(claim.extra)
    premises = []
    for hypothesis in kept:
        premises += normalise(hypothesis.relation)
    return lhs - claim.bound, premises


def normalise(relation) -> list:
    """``relation`` as premises ``(g, op)`` meaning ``g op 0`` with op in ``>=``, ``>``, ``==``; [] if unreadable."""
    if isinstance(relation, sp.And):
        return [p for arg in relation.args for p in normalise(arg)]
    if isinstance(relation, sp.Not) and isinstance(relation.args[0], sp.core.relational.Relational):
        return normalise(relation.args[0].negated)
    table = {sp.GreaterThan: (1, ">="), sp.StrictGreaterThan: (1, ">"), sp.LessThan: (-1, ">="),
             sp.StrictLessThan: (-1, ">"), sp.Equality: (1, "==")}
    if type(relation) not in table:
        return []
    sign, op = table[type(relation)]
    return [(_polynomial_side(sign * (relation.lhs - relation.rhs)), op)]


def _polynomial_side(g):
    """``g`` with a denominator of evident sign cleared (its sign kept), else as it is."""
    numerator, denominator = sp.fraction(sp.together(sp.expand(g)))
    sign = evident_sign(denominator)
    if sign in ("pos", "neg"):
        return sp.expand(numerator if sign == "pos" else -numerator)
    return sp.expand(g)


def premise_text(premise) -> str:
    g, op = premise
    return f"{sp.sstr(g)} {op} 0"


# -- signs that follow from the assumptions alone ----------------------------------------------------
def _term_sign(term):
    """``(sign, strict)`` of one product of a rational and powers of symbols, or ``None``."""
    coefficient, rest = term.as_coeff_Mul()
    if not coefficient.is_Rational or coefficient == 0:
        return None
    sign, strict = (1 if coefficient > 0 else -1), True
    for base, exponent in rest.as_powers_dict().items():
        if base == 1:
            continue
        if not isinstance(base, sp.Symbol) or not exponent.is_Integer:
            return None
        even = exponent % 2 == 0
        if base.is_positive or base.is_negative:
            sign *= 1 if (base.is_positive or even) else -1
        elif exponent < 0:
            return None  # a denominator that may vanish
        elif even:
            strict = strict and bool(base.is_nonzero)
        elif base.is_nonnegative or base.is_nonpositive:
            sign *= 1 if base.is_nonnegative else -1
            strict = False
        else:
            return None
    return sign, strict


def _sum_sign(expr):
    expr = sp.expand(expr)
    if expr == 0:
        return "zero"
    signs = [_term_sign(t) for t in sp.Add.make_args(expr)]
    if any(s is None for s in signs) or len({s for s, _ in signs}) != 1:
        return None
    sign = signs[0][0]
    strict = any(strict for _, strict in signs)
    return ("pos" if strict else "nonneg") if sign > 0 else ("neg" if strict else "nonpos")


def evident_sign(expr):
    """``pos``, ``nonneg``, ``zero``, ``nonpos``, ``neg`` where it follows from the symbols' sign
    assumptions term by term (numerator and denominator after ``together``), else ``None``."""
    expr = sp.sympify(expr)
    direct = _sum_sign(expr)  # negative powers of signed symbols are read term by term
    if direct is not None:
        return direct
    if not any(isinstance(n, sp.Pow) and n.exp.is_negative and not isinstance(n.base, sp.Symbol)
               for n in sp.preorder_traversal(expr)):
        return None  # no compound denominator: ``together`` would find the same terms
    numerator, denominator = sp.fraction(sp.together(expr))
    top, bottom = _sum_sign(numerator), _sum_sign(denominator)
    if top is None or bottom not in ("pos", "neg"):
        return None
    if bottom == "pos" or top == "zero":
        return top
    return {"pos": "neg", "nonneg": "nonpos", "nonpos": "nonneg", "neg": "pos"}[top]


# -- the pieces of the nonsmooth functions (this module's own table) ---------------------------------
def pieces_of(atom) -> list:
    """``[(value, condition)]`` covering the real line: sat(c) is 1 on c >= 1, -1 on c <= -1, c between;
    sign(0) = 0; Heaviside(0) = 1/2 or its second argument; Abs(c) = c on c >= 0, -c on c < 0."""
    c = atom.args[0]
    if isinstance(atom, sat):
        return [(sp.S.One, c >= 1), (sp.S.NegativeOne, c <= -1), (c, sp.And(c > -1, c < 1))]
    if isinstance(atom, sp.sign):
        return [(sp.S.One, c > 0), (sp.S.NegativeOne, c < 0), (sp.S.Zero, sp.Eq(c, 0))]
    if isinstance(atom, sp.Heaviside):
        at_zero = atom.args[1] if len(atom.args) > 1 else sp.S.Half
        return [(sp.S.One, c > 0), (sp.S.Zero, c < 0), (at_zero, sp.Eq(c, 0))]
    if isinstance(atom, sp.Abs):
        return [(c, c >= 0), (-c, c < 0)]
    if isinstance(atom, sp.Piecewise):
        if atom.args[-1].cond != sp.true:
            raise Rejected(f"Piecewise {atom} has no otherwise-branch")
        result, earlier = [], []
        for piece in atom.args:
            result.append((piece.expr, sp.And(piece.cond, *[sp.Not(e) for e in earlier])))
            earlier.append(piece.cond)
        return result
    raise Rejected(f"{atom} is not a function the checker splits")


# -- reading a certificate's expressions --------------------------------------------------------------
class Reader:
    def __init__(self, symbols):
        self.names = {s.name: s for s in symbols}

    def add(self, symbol):
        if symbol.name in self.names or symbol.name in _FUNCTIONS:
            raise Rejected(f"the new variable {symbol.name!r} is already a name of the claim")
        self.names[symbol.name] = symbol

    def __call__(self, text):
        if not isinstance(text, str) or not _TEXT.match(text) or not text.strip():
            raise Rejected(f"expression {text!r} is not plain exact arithmetic (no floats, no other characters)")
        for name in _NAME.findall(text):
            if name not in self.names and name not in _FUNCTIONS and name not in _LITERALS:
                raise Rejected(f"expression {text!r} names {name!r}, which is not a symbol of the claim")
        local = {**self.names, **_FUNCTIONS}
        for name in set(_NAME.findall(text)):
            if keyword.iskeyword(name) and name not in _LITERALS:  # a symbol named like a Python keyword (lambda): parsed under an alias
                alias = f"dzsym_keyword_{name}"
                text = re.sub(rf"\b{name}\b", alias, text)
                local[alias] = local.pop(name)
        try:
            return parse_expr(text, local_dict=local, global_dict={
                "Integer": sp.Integer, "Rational": sp.Rational, "Symbol": sp.Symbol}, evaluate=True)
        except Exception as error:  # noqa: BLE001 - whatever the parser says, the expression is not readable
            raise Rejected(f"expression {text!r} does not parse: {type(error).__name__}") from None


def _field(node, name, kind=None):
    if not isinstance(node, dict) or name not in node:
        raise Rejected(f"missing field {name!r}")
    value = node[name]
    if kind is not None and not isinstance(value, kind):
        raise Rejected(f"field {name!r} = {value!r} must be a {kind.__name__}")
    return value


def apply_state(state, mapping):
    residual, premises = state
    new = []
    for g, op in premises:
        g = sp.expand(sp.sympify(g).xreplace(mapping))
        sign = evident_sign(g)
        trivially = {">=": ("pos", "nonneg", "zero"), ">": ("pos",), "==": ("zero",)}[op]
        if sign in trivially or (g, op) in new:
            continue  # holds for every value, or said already: nothing left to use
        new.append((g, op))
    return residual.xreplace(mapping), new


def _sign_premises(symbol):
    facts = {"positive": (symbol, ">"), "negative": (-symbol, ">"), "nonnegative": (symbol, ">="),
             "nonpositive": (-symbol, ">=")}
    for name, fact in facts.items():
        if getattr(symbol, f"is_{name}"):
            return [fact]
    return []


def substitute_premise(state, premise, variable, slack):
    """The state after reading ``premise`` as ``g = slack`` and solving for ``variable`` (see Notes)."""
    residual, premises = state
    value = solve_premise(premise, variable, slack)
    kept = [p for p in premises if p != premise] + _sign_premises(variable)
    return apply_state((residual, kept), {variable: value})


def multiply_premise(state, premise, multiplier):
    """The state with ``multiplier * g`` added to the residual: ``-R`` is at least what is left, as
    ``multiplier >= 0`` (evidently) and ``g >= 0``; for ``g == 0`` any multiplier."""
    residual, premises = state
    g, op = premise
    if op != "==" and evident_sign(multiplier) not in ("pos", "nonneg"):
        raise Rejected(f"multiplier {multiplier} of {premise_text(premise)} is not evidently nonnegative")
    return sp.expand(residual + multiplier * g), premises


def solve_premise(premise, variable, slack):
    """``variable``'s value from ``g = slack`` (``g == 0`` when ``slack`` is ``None``); raises :class:`Rejected`."""
    g, _ = premise
    numerator, denominator = sp.fraction(sp.together(g))
    if variable in denominator.free_symbols or evident_sign(denominator) not in ("pos", "neg"):
        raise Rejected(f"{premise_text(premise)}: its denominator {denominator} has no evident sign in {variable}")
    poly = sp.Poly(sp.expand(numerator), variable)
    if poly.degree() != 1:
        raise Rejected(f"{premise_text(premise)} is not linear in {variable}")
    a, b = poly.all_coeffs()
    if variable in a.free_symbols | b.free_symbols:
        raise Rejected(f"{premise_text(premise)} is not linear in {variable}")
    if evident_sign(a) not in ("pos", "neg"):
        raise Rejected(f"{premise_text(premise)}: the coefficient {a} of {variable} has no evident sign")
    return sp.expand(((sp.S.Zero if slack is None else slack) * denominator - b) / a)


def gram_value(basis, matrix):
    """``z^T G z``; raises :class:`Rejected` unless ``G`` is symmetric and PSD by exact LDL^T."""
    n = len(basis)
    if n == 0 or len(matrix) != n or any(len(row) != n for row in matrix):
        raise Rejected(f"Gram matrix is not {n}x{n}")
    work = [[sp.cancel(entry) for entry in row] for row in matrix]
    for i in range(n):
        for j in range(i):
            if sp.cancel(work[i][j] - work[j][i]) != 0:
                raise Rejected(f"Gram matrix is not symmetric at ({i}, {j})")
    value = sp.expand(sum(work[i][j] * basis[i] * basis[j] for i in range(n) for j in range(n)))
    for k in range(n):
        pivot = work[k][k]
        below = [i for i in range(k + 1, n) if work[i][k] != 0]
        sign = evident_sign(pivot)
        if below and sign != "pos":
            raise Rejected(f"Gram matrix is not PSD by LDL^T: pivot {k} = {pivot} is not evidently positive")
        if not below and sign not in ("pos", "nonneg", "zero"):
            raise Rejected(f"Gram matrix is not PSD by LDL^T: pivot {k} = {pivot} is not evidently nonnegative")
        for i in below:
            for j in range(k + 1, n):
                work[i][j] = sp.cancel(work[i][j] - work[i][k] * work[k][j] / pivot)
    return value


# -- the tree ------------------------------------------------------------------------------------
def _conditions_text(conditions) -> str:
    return " & ".join(conditions) or "everywhere"


class _Walk:
    def __init__(self, reader):
        self.read, self.leaves = reader, []

    def node(self, node, state, conditions):
        if not isinstance(node, dict):
            raise Rejected("a tree node must be an object")
        if "split" in node:
            return self.split(node, state, conditions)
        where = _conditions_text(conditions)
        kind = node.get("kind")
        try:
            if kind == "solver":
                reason = f"rests on {_field(node, 'solver', str)}'s word: {node.get('reason', '')}".rstrip(": ")
                self.leaves.append(LeafResult(where, "solver", False, reason))
                return
            if kind == "empty":
                raise Rejected("an empty piece must be given by its split, not as a leaf")
            self.check_statement(node, state)
            self.leaf(node, state, kind)
            self.leaves.append(LeafResult(where, kind, True))
        except Rejected as rejected:
            self.leaves.append(LeafResult(where, str(kind), False, str(rejected)))

    def split(self, node, state, conditions):
        residual, premises = state
        text = _field(node, "split", str)
        found = {a for e in [residual, *(g for g, _ in premises)] for a in sp.sympify(e).atoms(sp.Function)
                 if isinstance(a, (sat, sp.sign, sp.Heaviside, sp.Piecewise, sp.Abs)) and sp.sstr(a) == text}
        if len(found) != 1:
            raise Rejected(f"split {text!r}: no such function in the region's residual or premises")
        atom = found.pop()
        branches = _field(node, "branches", list)
        table = pieces_of(atom)
        if len(branches) != len(table):
            raise Rejected(f"split {text!r} has {len(branches)} branches for {len(table)} pieces: the regions "
                           "would not cover the domain")
        for branch, (value, condition) in zip(branches, table):
            condition = sp.simplify_logic(condition) if isinstance(condition, sp.logic.boolalg.BooleanFunction) \
                else condition
            label = conditions + [str(condition)]
            if condition == sp.false:
                if branch.get("kind") != "empty":
                    raise Rejected(f"split {text!r}: the piece {value} is empty and must be marked so")
                self.leaves.append(LeafResult(_conditions_text(label), "empty", True))
                continue
            new = apply_state((residual, premises + normalise(condition)), {atom: value})
            self.node(branch, new, label)

    def check_statement(self, node, state):
        residual, premises = state
        stated = _field(node, "premises", list)
        mine = {premise_text(p) for p in premises}
        for text in stated:
            if text not in mine:
                raise Rejected(f"the certificate states the premise {text!r}, which this region does not have")
        for text in sorted(mine - set(stated)):
            raise Rejected(f"the region's premise {text!r} is missing from the certificate")
        if sp.expand(self.read(_field(node, "residual", str)) - residual) != 0:
            raise Rejected("the certificate's residual is not this region's V' - W")

    def leaf(self, node, state, kind):
        residual, premises = state
        for known in node.get("abs_signs", []):  # |x| = x on a region with x >= 0 among its premises (-x: -x >= 0)
            atom, text = self.read(_field(known, "atom", str)), _field(known, "premise", str)
            chosen = [p for p in premises if premise_text(p) == text and p[1] in (">=", ">")]
            if not isinstance(atom, sp.Abs) or not chosen:
                raise Rejected(f"abs_signs: {text!r} is not a premise of the region, or {atom} not an Abs")
            g, x = sp.expand(chosen[0][0]), sp.expand(atom.args[0])
            if g not in (x, -x):
                raise Rejected(f"abs_signs: {text!r} gives no sign of {x}")
            residual, premises = apply_state((residual, premises), {atom: g})
        for abstraction in node.get("abs", []):
            atom, slack = self.read(_field(abstraction, "atom", str)), sp.Symbol(_field(abstraction, "slack", str),
                                                                             nonnegative=True)
            if not isinstance(atom, sp.Abs):
                raise Rejected(f"{atom} is not an Abs to name")
            self.read.add(slack)
            residual, premises = apply_state((residual, premises + [(slack - atom.args[0], ">="),
                                                               (slack + atom.args[0], ">=")]), {atom: slack})
        state = (residual, premises)
        for step in _field(node, "steps", list):
            text = _field(step, "premise", str)
            chosen = [p for p in state[1] if premise_text(p) == text]
            if not chosen:
                raise Rejected(f"step uses {text!r}, which is not among the region's premises at that step")
            if "multiplier" in step:  # -R >= -R - A g on the region: the premise g >= 0 times A >= 0
                state = multiply_premise(state, chosen[0], self.read(_field(step, "multiplier", str)))
                continue
            slack = None
            if chosen[0][1] != "==":
                slack = sp.Symbol(_field(step, "slack", str), **({"positive": True} if chosen[0][1] == ">"
                                                                  else {"nonnegative": True}))
                self.read.add(slack)
            variable = self.read(_field(step, "solve_for", str))
            if not isinstance(variable, sp.Symbol):
                raise Rejected(f"solve_for {variable} is not a variable")
            state = substitute_premise(state, chosen[0], variable, slack)
        residual, premises = state
        if kind == "infeasible":
            text = _field(node, "violated", str)
            chosen = [p for p in premises if premise_text(p) == text]
            if not chosen:
                raise Rejected(f"the violated premise {text!r} is not among the premises after the steps")
            g, op = chosen[0]
            sign = evident_sign(g)
            if not (sign == "neg" or (sign in ("nonpos", "zero") and op == ">") or (op == "==" and sign in ("pos", "neg"))):
                raise Rejected(f"{text} is not evidently violated (its sign: {sign or 'not evident'})")
            return
        if kind != "sign":
            raise Rejected(f"unknown certificate kind {kind!r}")
        target = -residual
        for block in node.get("gram", []):
            basis = [self.read(e) for e in _field(block, "basis", list)]
            matrix = [[self.read(e) for e in row] for row in _field(block, "matrix", list)]
            target -= gram_value(basis, matrix)
        sign = evident_sign(target)
        if sign not in ("pos", "nonneg", "zero"):
            raise Rejected("after the steps, -(V' - W) minus the Gram blocks is not a sum of evidently "
                           "nonnegative terms")


def apply_coordinates(certificate, state, reader):
    change = certificate.get("coordinates")
    if not change:
        return state
    definitions = [(sp.Symbol(_field({"n": n}, "n", str), real=True), e) for n, e in
                   _field(change, "definitions", list)]
    replaced = [reader(name) for name in _field(change, "replaced", list)]
    equations = [new - reader(text) for new, text in definitions]
    for new, _ in definitions:
        reader.add(new)
    if len(replaced) != len(definitions) or not all(isinstance(r, sp.Symbol) for r in replaced):
        raise Rejected("coordinates: one replaced variable per new coordinate")
    solutions = sp.solve(equations, replaced, dict=True)
    if len(solutions) != 1 or set(solutions[0]) != set(replaced):
        raise Rejected("coordinates: the change does not determine the replaced variables uniquely")
    for variable, value in solutions[0].items():
        if value.free_symbols & set(replaced) or evident_sign(sp.fraction(sp.together(value))[1]) not in ("pos", "neg"):
            raise Rejected(f"coordinates: {variable} = {value} is not defined for every value of the parameters")
    residual, premises = state
    premises = premises + [p for r in replaced for p in _sign_premises(r)]
    return apply_state((residual, premises), solutions[0])


def check_certificate(certificate: dict, derivation, claim) -> CheckResult:
    """Check one certificate (a parsed JSON object) against the claim of ``derivation`` it names."""
    if not isinstance(certificate, dict) or certificate.get("format") != FORMAT:
        raise CertificateError(f"not a {FORMAT} file (format={certificate.get('format') if isinstance(certificate, dict) else None!r})")
    if certificate.get("version") != VERSION:
        raise CertificateError(f"certificate version={certificate.get('version')!r}; this checker reads {VERSION}")
    try:
        if certificate.get("claim") != claim.id or certificate.get("derivation") != derivation.name:
            raise Rejected(f"the certificate is for claim {certificate.get('claim')!r} of "
                           f"{certificate.get('derivation')!r}, not {claim.id!r} of {derivation.name!r}")
        residual, premises = claim_statement(derivation, claim)
        symbols = residual.free_symbols.union(*(g.free_symbols for g, _ in premises))
        reader = Reader(symbols)
        state = apply_coordinates(certificate, (residual, premises), reader)
        walk = _Walk(reader)
        walk.node(_field(certificate, "tree", dict), state, [])
    except Rejected as rejected:
        return CheckResult(claim.id, derivation.name, False, (), str(rejected))
    leaves = tuple(walk.leaves)
    bad = [leaf for leaf in leaves if not leaf.accepted and leaf.kind != "solver"]
    reason = "; ".join(f"region '{leaf.conditions}': {leaf.reason}" for leaf in bad)
    return CheckResult(claim.id, derivation.name, not bad, leaves, reason)


def check_directory(directory, derivations_for) -> list:
    """Check every ``*.json`` certificate of ``directory``; ``derivations_for(law)`` gives the law's derivations."""
    results = []
    for path in sorted(Path(directory).glob("*.json")):
        try:
            certificate = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as error:
            raise CertificateError(f"{path}: not a readable certificate ({error})") from None
        if not isinstance(certificate, dict):
            raise CertificateError(f"{path}: not a {FORMAT} file")
        pairs = [(d, c) for d in derivations_for(certificate.get("law")) for c in d.claims
                 if c.id == certificate.get("claim") and d.name == certificate.get("derivation")]
        if not pairs:
            results.append((path, CheckResult(str(certificate.get("claim")), str(certificate.get("derivation")),
                                              False, (), f"law {certificate.get('law')!r} has no such claim")))
            continue
        results.append((path, check_certificate(certificate, *pairs[0])))
    return results
