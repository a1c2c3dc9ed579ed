"""Finding derivations (bundled or a user's file) and verifying all their claims."""

from __future__ import annotations

import importlib
import importlib.util
from pathlib import Path

from dzsym.derive.derivation import Derivation
from dzsym.errors import DerivationError
from dzsym.prove.check import ProverSettings, prove_claim

__all__ = ["load_derivations", "bundled_derivations", "select", "verify", "verify_bundled", "summary_exit_code"]


def _derivations_of(module) -> list:
    name = module.__name__
    if hasattr(module, "derivations"):
        try:
            found = module.derivations()
        except DerivationError:
            raise
        except Exception as error:  # a user's function: report its own error, not ours
            raise DerivationError(
                f"module {name!r}: derivations() raised {type(error).__name__}: {error}"
            ) from error
        where = "derivations()"
    elif hasattr(module, "DERIVATIONS"):
        found, where = module.DERIVATIONS, "DERIVATIONS"
    elif hasattr(module, "derivation"):
        found, where = [module.derivation()], "derivation()"
    else:
        raise DerivationError(
            f"module {name!r} defines no derivations: give it a function derivations() "
            "returning a list of dzsym.Derivation (or a DERIVATIONS list)"
        )
    if found is None:
        raise DerivationError(f"module {name!r}: {where} returned None; return a list of Derivation objects "
                              "(did the function forget its return?)")
    if isinstance(found, Derivation):
        raise DerivationError(f"module {name!r}: {where} returned a single Derivation ({found.name!r}); "
                              f"return a list of them: [{found.name}]")
    if isinstance(found, str | bytes) or not hasattr(found, "__iter__"):
        raise DerivationError(f"module {name!r}: {where} returned {type(found).__name__} {found!r}, "
                              "not a list of Derivation objects")
    found = list(found)
    for item in found:
        if not isinstance(item, Derivation):
            raise DerivationError(f"module {name!r} returned {type(item).__name__}, not a Derivation")
    if not found or not any(d.claims for d in found):
        raise DerivationError(
            f"module {name!r} has no claims ({len(found)} derivation(s), none with a claim): nothing would be "
            "verified; give each Derivation its claims=(Claim(...), ...)"
        )
    return found


def load_derivations(spec: str) -> list:
    """Derivations from a bundled module name (``wang2004``) or a Python file path."""
    path = Path(spec)
    if spec.endswith(".py") or path.exists():
        if not path.is_file():
            raise DerivationError(f"derivation file {spec!r} does not exist")
        module_spec = importlib.util.spec_from_file_location(f"dzsym_user_{path.stem}", path)
        module = importlib.util.module_from_spec(module_spec)
        try:
            module_spec.loader.exec_module(module)
        except DerivationError:
            raise
        except Exception as error:  # a user's file: report its own error, not ours
            raise DerivationError(f"importing {spec!r} failed: {type(error).__name__}: {error}") from error
        return _derivations_of(module)
    from derivations import BUNDLED

    if spec not in BUNDLED:
        raise DerivationError(f"no bundled derivation {spec!r}; bundled are {', '.join(BUNDLED)}")
    return _derivations_of(importlib.import_module(f"derivations.{spec}"))


def bundled_derivations() -> list:
    from derivations import BUNDLED

    return [d for name in BUNDLED for d in load_derivations(name)]


def select(name: str | None, *, claim: str | None = None) -> list:
    """``(derivation, claim)`` pairs for a module, a file, a derivation name or a claim id.

    Parameters
    ----------
    name : str or None
        A bundled module, a path to a derivation file, a derivation name or a claim id; ``None``
        for every bundled claim.
    claim : str, optional, keyword-only
        Keep only the claim with this id (``dzsym verify FILE --claim ID``).

    Raises
    ------
    DerivationError
        When nothing matches, listing what there is.
    """
    pairs = _select(name)
    if claim is None:
        return pairs
    kept = [(d, c) for d, c in pairs if c.id == claim]
    if not kept:
        ids = ", ".join(sorted({c.id for _, c in pairs}))
        raise DerivationError(f"claim={claim!r} is not among the claims of {name or 'the bundle'}: {ids}")
    return kept


def _select(name: str | None) -> list:
    if name is None:
        return [(d, c) for d in bundled_derivations() for c in d.claims]
    from derivations import BUNDLED

    if name in BUNDLED or name.endswith(".py") or Path(name).exists():
        return [(d, c) for d in load_derivations(name) for c in d.claims]
    pairs = [(d, c) for d in bundled_derivations() for c in d.claims if name in (d.name, c.id)]
    if not pairs:
        ids = sorted({c.id for d in bundled_derivations() for c in d.claims})
        raise DerivationError(f"{name!r} is neither a bundled module, a file, a derivation nor a claim; "
                              f"claims are {', '.join(ids)}")
    return pairs


def verify(pairs, *, settings: ProverSettings | None = None, progress=None) -> list:
    """Decide each ``(derivation, claim)``; ``progress(verdict)`` is called after each.

    Each claim is decided on its own: one that the provers fail on is the verdict ``error``
    (see :func:`~dzsym.prove.check.prove_claim`) and the others go on.
    """
    verdicts = []
    for derivation, claim in pairs:
        verdict = prove_claim(derivation, claim, settings)
        verdicts.append(verdict)
        if progress is not None:
            progress(verdict)
    return verdicts


def verify_bundled(name: str | None = None, *, settings: ProverSettings | None = None, progress=None) -> list:
    """Every bundled claim (or those ``name`` selects)."""
    return verify(select(name), settings=settings, progress=progress)


def summary_exit_code(verdicts) -> int:
    """0 when every claim passes, 1 when any fails (refuted, or proved where refutation was expected,
    vacuous, an error), 2 when some are unknown and none fails, or when there is no claim at all."""
    statuses = {v.status for v in verdicts}
    if not verdicts:
        return 2
    if "FAIL" in statuses:
        return 1
    if "unknown" in statuses:
        return 2
    return 0


