"""What a law's declaration holds: the records a user writes into :func:`dzsym.derive.declare.declare`.

:class:`Estimate` (an update law with its gain, start, projection set), :class:`Variant` (a finding
read at other signals), the symbols the builders write a law in (:func:`signals_of`, :data:`SLOPE`,
:data:`KNOWN_BOUNDS`, :func:`class_b_unknowns`), and the :class:`Declaration` a declared case
carries (what was given, what derived, where), which :func:`describe` turns into the rows
``dzsym list FILE`` prints.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from dzsym.derive.class_a import class_a_signals
from dzsym.derive.class_b import class_b_signals
from dzsym.errors import DerivationError
from dzsym.model.examples import Horizons
from dzsym.model.plants import PlantA, PlantB

__all__ = ["DEFAULT_HORIZONS", "KNOWN_BOUNDS", "SLOPE", "ClassBUnknowns", "Declaration", "Estimate", "Fields", "Variant",
           "class_b_unknowns", "describe", "signals_of"]

#: The derivation's unknown dead-zone slope and the known bounds of it and of ``|d(v)|`` (paper 001 A4, eq. 5).
SLOPE = sp.Symbol("m", positive=True)
KNOWN_BOUNDS = sp.symbols("m_min m_max rho", positive=True)
#: Horizons of a law that states none: an RK4 step of 0.1 ms (transients up to about 1e3 1/s), 5 s runs
#: (several periods of a reference of unit frequency), 1 s per property draw.
DEFAULT_HORIZONS = Horizons(dt=1e-4, t_final=5.0, check=1.0)


@dataclass(frozen=True)
class Estimate:
    """One adaptive estimate: its update law, its adaptation gain and where it starts.

    Parameters
    ----------
    rate : Expr
        The update law, in signal symbols (projection written as ``Piecewise``).
    gain : Symbol, optional
        The adaptation gain (``gamma`` in ``(thetahat - theta)^2/(2 gamma)``): the standard
        candidate ``V`` needs it; a law that gives ``lyapunov`` may leave it out.
    start : float
        The initial estimate of the simulations.
    within : (Symbol, Symbol), optional
        The projection set ``(lower, upper)`` the estimate must never leave (class B).
    of : Symbol, optional
        The unknown it estimates, where the standard candidate cannot tell (class B: estimates after
        those of ``Phi`` and each ``|Psi_i|``, such as theorem 2's ``beta``).

    Notes
    -----
    An observer state of a class-B law is declared the same way: its ``gain`` is the weight ``P_j``
    of its error in ``V`` (``|Psi_k(j)| P_j Ztilde_j^2/2``, paper 000 A3).
    """

    rate: object
    gain: object = None
    start: float = 0.0
    within: tuple | None = None
    of: object = None


@dataclass(frozen=True)
class Variant:
    """A finding: the declared law's derivation read at other signals (a structure the proof needs, dropped).

    ``signals`` are :func:`dzsym.derive.class_b.class_b_signals` with ``dense_G`` or ``full_B``, say;
    the law's pieces must then be functions of the signals. ``claims`` are the variant's own (expected
    refuted, with their own ids).
    """

    name: str
    signals: object
    claims: tuple


@dataclass(frozen=True)
class ClassBUnknowns:
    """A class-B derivation's unknowns: ``Phi = 1/m``, ``Psi = Phi Theta`` (signs known), ``w`` and ``Ztilde``."""

    Phi: sp.Symbol
    Psi: tuple
    w: sp.Symbol
    Z_tilde: tuple

    def __iter__(self):
        """``Phi, Psi, w, Z_tilde = class_b_unknowns(plant)``."""
        return iter((self.Phi, self.Psi, self.w, self.Z_tilde))


def class_b_unknowns(plant: PlantB) -> ClassBUnknowns:
    """The unknowns a class-B derivation is written in, with the signs of ``Psi`` the plant declares (A4)."""
    if not isinstance(plant, PlantB):
        raise DerivationError(f"plant={plant!r}: class_b_unknowns needs a dzsym.PlantB")
    psi = tuple(sp.Symbol(f"Psi_{i + 1}", positive=True) if sign > 0 else sp.Symbol(f"Psi_{i + 1}", negative=True)
                for i, sign in enumerate(plant.parameter_signs))
    return ClassBUnknowns(sp.Symbol("Phi", positive=True), psi, sp.Symbol("w", positive=True),
                          sp.symbols(f"Ztilde_1:{len(plant.unmeasured) + 1}", real=True))


@dataclass(frozen=True)
class Declaration:
    """What :func:`declare` was given and what it derived, for ``dzsym list`` and the error messages.

    ``given`` names the fields the user wrote; ``derived`` maps each other field to a sentence saying
    what it was derived from; ``where`` is the file and line of the ``declare(...)`` call.
    """

    given: tuple
    derived: dict
    where: str = ""
    filter_pole: object = None
    boundary_layer: object = None

def signals_of(plant) -> object:
    """The pointwise signal symbols of ``plant``'s class (class A: ``s``, ``u_fd``, ``Y_i``, ``d``; class B:
    ``s``, ``alpha``, ``r_i``, ``G``, ``B``, ``a_j``, ``Zhat_j``, ``d``)."""
    if isinstance(plant, PlantA):
        return class_a_signals(len(plant.coefficients))
    if isinstance(plant, PlantB):
        return class_b_signals(len(plant.unmeasured), len(plant.parameters), plant.coupling_columns())
    raise DerivationError(f"plant={plant!r}: a declared law needs a dzsym.PlantA or dzsym.PlantB")

class Fields:
    """The declaration's arguments, with the refusals that say which line to add."""

    def __init__(self, name, where, values):
        self.name, self.where, self.values = name, where, values

    def refuse(self, message: str):
        raise DerivationError(f"law {self.name!r}: {message}")

    def need(self, field_name: str, line: str):
        value = self.values.get(field_name)
        if value is None:
            self.refuse(f"declare(...) has no {field_name}; add the line  {line}")
        return value

#: The fields ``dzsym list`` shows for a declared case, in order, with how each is read off the case.
_SHOWN = (
    ("lyapunov", lambda case: str(case.realized[0].lyapunov) if case.realized else "(no derivation)"),
    ("filter_pole", lambda case: str(case.declaration.filter_pole)),
    ("boundary_layer", lambda case: str(case.declaration.boundary_layer)),
    ("state_box", lambda case: ", ".join(f"{k} in [{lo:g}, {hi:g}]" for k, (lo, hi) in case.state_box.items())),
    ("horizons", lambda case: (f"dt={case.horizons.dt:g} s, t_final={case.horizons.t_final:g} s, "
                               f"check={case.horizons.check:g} s") if case.horizons else "none"),
    ("properties", lambda case: ", ".join(case.properties) or "none"),
    ("dissipation", lambda case: "; ".join(law.claim for law in case.dissipations) or "none"),
    ("property_values", lambda case: ", ".join(f"{k}={v}" for k, v in case.property_values.items()) or "none"),
    ("hypothesis_values", lambda case: ", ".join(f"{k}={v:g}" for k, v in case.hypothesis_values.items()) or "none"),
    ("presets", lambda case: ", ".join(case.presets) or "none"),
    ("design_conditions", lambda case: "declared" if case.design_conditions else "none"),
)


def describe(case) -> list:
    """``[(field, value, "given" or "derived: why")]`` for a case made by :func:`declare` (else ``[]``)."""
    declaration = case.declaration
    if not isinstance(declaration, Declaration):
        return []
    rows = []
    for name, read in _SHOWN:
        if name in declaration.derived:
            note = f"derived: {declaration.derived[name]}"
        elif name in declaration.given:
            note = "given"
        else:
            continue
        rows.append((name, read(case), note))
    return rows
