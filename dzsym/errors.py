"""The package's own exceptions.

Every error dzsym raises on bad input is a :class:`DzsymError`; each subclass also
subclasses the builtin a caller would naturally catch (``ValueError``, ``TypeError``,
``RuntimeError``), in the manner of python-control's ``ControlDimension``.
Messages name the field, the value and, where there is one, the fix.
"""

from __future__ import annotations

__all__ = [
    "DzsymError",
    "ModelError",
    "DerivationError",
    "UnsupportedExpressionError",
    "CodegenError",
    "CompilerNotFound",
    "IntegratorStalled",
    "SimulationError",
    "ResultsError",
    "SolverError",
    "DzsymWarning",
    "DerivationWarning",
    "StoreError",
    "UnsafePathError",
]


class DzsymError(Exception):
    """Root of every error raised by dzsym."""


class ModelError(DzsymError, ValueError):
    """A plant, dead zone or design parameter is out of its admissible range or of the wrong shape."""


class DerivationError(DzsymError, ValueError):
    """A derivation is ill-formed: an undeclared symbol, a hypothesis that is not a relation, ..."""


class UnsupportedExpressionError(DzsymError, TypeError):
    """An expression node that a translator (to z3, to CasADi) cannot represent faithfully."""


class CodegenError(DzsymError, RuntimeError):
    """Code generation or compilation failed; the message carries the compiler's own output."""


class SimulationError(DzsymError, RuntimeError):
    """A closed-loop integration blew up: the message names the time and the signal."""


class IntegratorStalled(SimulationError):
    """The adaptive integrator ran out of steps before the horizon (no signal blew up): a limit of the
    integrator near a chattering surface, not a finding about the law."""


class CompilerNotFound(CodegenError):
    """No C compiler on this machine: set ``CC`` or install one (``gcc``, ``clang``)."""


class ResultsError(DzsymError, ValueError):
    """A results file that cannot be read back (missing, not JSON, or not from ``dzsym check``)."""


class SolverError(DzsymError, RuntimeError):
    """A prover could not finish a claim: too many regions, a solver that failed. Reported as a verdict."""


class DzsymWarning(UserWarning):
    """Root of every warning dzsym issues."""


class DerivationWarning(DzsymWarning):
    """A derivation is well-formed but suspicious: a rate for a state the Lyapunov candidate ignores."""


class StoreError(DzsymError, ValueError):
    """A sweep's results store that cannot be used: another law's, seed's or version's, damaged, or busy."""


class UnsafePathError(DzsymError, ValueError):
    """A path read from a file (a manifest, a report's list of written files) that leaves its folder."""
