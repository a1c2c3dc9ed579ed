"""Turn a bundled law's name or a user's file into :class:`~dzsym.derive.case.Case` records.

This is the one module that imports the bundled laws, the package ``dzsym.bundled`` (the
repository's ``derivations/``, installed under dzsym's own namespace); every other stage takes the
cases it returns as objects.

A law file is executed as Python (like a ``conftest.py``), with its own folder importable, and
declares, in order of preference:

- ``CASE``: one :class:`~dzsym.derive.case.Case`, or ``CASES``: a sequence of them, or
  ``cases()`` returning one;
- otherwise ``derivations()`` (or ``DERIVATIONS``, or ``derivation()``): derivations alone, which
  become one case named after the file that only ``dzsym verify`` can take.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import dzsym.bundled as bundle
from dzsym.derive.case import Case
from dzsym.derive.derivation import Derivation
from dzsym.errors import DerivationError

__all__ = ["Experiment", "bundled_names", "bundled_cases", "bundled_experiments", "bundled_generated_root",
           "law_name", "load_cases", "load_case",
           "is_law_file"]


def bundled_names() -> tuple:
    """The names of the bundled laws, in the order they are reported."""
    return tuple(bundle.BUNDLED)


def _bundled_case(name: str) -> Case:
    module = importlib.import_module(f"{bundle.__name__}.{name}")
    case = _cases_of(module, f"derivations/{name}.py")[0]
    return replace(case, origin=case.origin or f"derivations/{name}.py")


def bundled_generated_root() -> Path:
    """The committed generated code of the bundled laws, whatever the working directory.

    An installed wheel carries it inside the bundle (``dzsym/bundled/generated``); a checkout keeps
    it beside ``derivations/`` at the repository's top level.
    """
    here = Path(bundle.__file__).resolve().parent
    inside = here / "generated"
    return inside if inside.is_dir() else here.parent / "generated"


def bundled_cases() -> tuple:
    """Every bundled law's case."""
    return tuple(_bundled_case(name) for name in bundled_names())


@dataclass(frozen=True)
class Experiment:
    """A paper's experiment: a runner over the cases it simulates (``runner(*cases, t_final=..., ...)``).

    ``check_t_final`` is the horizon of its short run in ``dzsym check``.
    """

    name: str
    cases: tuple
    runner: object
    check_t_final: float

    def run(self, **options):
        return self.runner(*self.cases, **options)


def bundled_experiments() -> tuple:
    """The papers' experiments (the bundle's ``EXPERIMENTS``), each with its cases loaded."""
    experiments = []
    for name, declared in bundle.EXPERIMENTS.items():
        module = importlib.import_module(f"dzsym.experiments.{name}")
        cases = tuple(_bundled_case(c) for c in declared["cases"])
        experiments.append(Experiment(name, cases, module.run, float(declared["check_t_final"])))
    return tuple(experiments)


def is_law_file(target: str) -> bool:
    """Whether ``target`` names a file rather than a bundled law (``.py``, or a path that exists)."""
    return target.endswith(".py") or Path(target).exists()


def _derivation_list(found, origin: str) -> list:
    if found is None:
        raise DerivationError(f"{origin}: derivations() returned None; return a list of Derivation objects "
                              "(did the function forget its return?)")
    if isinstance(found, Derivation):
        raise DerivationError(f"{origin}: derivations() returned a single Derivation ({found.name!r}); "
                              f"return a list of them: [{found.name}]")
    if isinstance(found, (str, bytes)) or not hasattr(found, "__iter__"):
        raise DerivationError(f"{origin}: derivations() returned {type(found).__name__}, not a list of "
                              "dzsym Derivation records")
    items = list(found)
    for item in items:
        if not isinstance(item, Derivation):
            raise DerivationError(f"{origin}: derivations() returned a {type(item).__name__} among its items, "
                                  "not a dzsym Derivation")
    if not any(d.claims for d in items):
        raise DerivationError(f"{origin} has no claims ({len(items)} derivation(s), none with a claim): nothing "
                              "would be verified; give each Derivation its claims=(Claim(...), ...)")
    return items


def _call(function, origin: str):
    """A user's ``derivations()`` or ``cases()``: its own error is reported as the file's, in one line."""
    try:
        with contextlib.redirect_stdout(sys.stderr):  # its prints must not mix with a command's (JSON) output
            return function()
    except DerivationError:
        raise
    except SystemExit as exit_:
        raise DerivationError(f"{origin}: {function.__name__}() called sys.exit({exit_.code!r})") from None
    except Exception as error:
        raise DerivationError(f"{origin}: {function.__name__}() failed: {type(error).__name__}: {error}") from error


def _cases_of(module, origin: str) -> list:
    if hasattr(module, "CASE"):
        declared = [module.CASE]
    elif hasattr(module, "CASES"):
        declared = list(module.CASES)
    elif hasattr(module, "cases"):
        declared = _call(module.cases, origin)
        declared = [declared] if isinstance(declared, Case) else list(declared)
    else:
        for attribute in ("derivations", "DERIVATIONS", "derivation"):
            if hasattr(module, attribute):
                found = getattr(module, attribute)
                found = _call(found, origin) if callable(found) else found
                if attribute == "derivation" and isinstance(found, Derivation):
                    found = [found]  # derivation() declares one
                stem = Path(origin).stem
                return [Case(name=stem, title=stem, source=origin, derivations=_derivation_list(found, origin),
                             origin=origin)]
        raise DerivationError(
            f"{origin} declares no law: give it CASE = dzsym.Case(...) (every stage), or a function "
            "derivations() returning a list of dzsym.Derivation (verify only)"
        )
    for item in declared:
        if not isinstance(item, Case):
            raise DerivationError(f"{origin}: CASE is a {type(item).__name__}, not a dzsym.Case")
    if not declared:
        raise DerivationError(f"{origin} declares an empty list of cases")
    return [replace(case, origin=case.origin or origin) for case in declared]


def _line_of(error: BaseException, path: Path) -> str:
    """``path:line`` of the last line of the user's file that the error passed through (its declaration)."""
    target, line = str(path.resolve()), None
    trace = error.__traceback__
    while trace is not None:
        if str(Path(trace.tb_frame.f_code.co_filename).resolve()) == target:
            line = trace.tb_lineno
        trace = trace.tb_next
    return f"{path}:{line}" if line is not None else str(path)


def _load_file(path: Path) -> list:
    if not path.is_file():
        raise DerivationError(f"law file {str(path)!r} does not exist")
    if path.suffix != ".py":
        raise DerivationError(f"law file {str(path)!r} is not a Python file (.py)")
    module_name = f"dzsym_law_{abs(hash(str(path.resolve()))):x}_{path.stem}"
    spec = importlib.util.spec_from_file_location(module_name, path)
    module = importlib.util.module_from_spec(spec)
    folder = str(path.resolve().parent)
    sys.path.insert(0, folder)  # the file's helpers beside it import as they would for the user
    try:
        # A law file's prints go to stderr: stdout is the command's own (``--json``: JSON and nothing else).
        with contextlib.redirect_stdout(sys.stderr):
            spec.loader.exec_module(module)
    except DerivationError as error:  # a declaration refused: said at the file and line that declared it
        raise DerivationError(f"{_line_of(error, path)}: {error}") from None
    except SystemExit as exit_:  # the file called sys.exit(): its own choice, reported, not ours to exit with
        raise DerivationError(f"executing {str(path)!r} stopped: it called sys.exit({exit_.code!r})") from None
    except Exception as error:  # a user's file: report its own error, not ours
        raise DerivationError(f"executing {str(path)!r} failed at {_line_of(error, path)}: "
                              f"{type(error).__name__}: {error}") from error
    finally:
        if sys.path and sys.path[0] == folder:
            sys.path.pop(0)
    cases = _cases_of(module, str(path))
    for case in cases:
        _require_agreement(case)
    return cases


def _require_agreement(case: Case) -> None:
    """A law file's derivations must be its loop's error dynamics (:func:`~dzsym.derive.case.check_agreement`)."""
    for agreement in case.agreement():
        if not agreement.holds:
            point = ", ".join(f"{k}={v:.4g}" for k, v in agreement.point.items())
            if agreement.state.startswith("V "):
                hint = (f"derivation {agreement.derivation!r}'s candidate is not the loop's V output; if it is a "
                        "step's own candidate (backstepping's V1), declare Derivation(loop_candidate=False) on "
                        "it, or loop_candidate=True on the derivation whose V the loop simulates")
            else:
                hint = (f"the derivation's rate of {agreement.state} is not the closed loop's along its "
                        "realization")
            raise DerivationError(f"{case.origin}: {agreement} (at {point}): {hint}")


def load_cases(target: str | None = None) -> tuple:
    """The cases ``target`` names: every bundled law (``None``), one bundled law, or a file's.

    Bundled names are looked up before the file system, so a file in the working directory named
    like a bundled law does not shadow it (write ``./wang2004.py`` for the file).
    """
    if target is None:
        return bundled_cases()
    names = bundled_names()
    if target in names:
        return (_bundled_case(target),)
    if is_law_file(target):
        return tuple(_load_file(Path(target)))
    raise DerivationError(f"{target!r} is neither a bundled law ({', '.join(names)}) nor a law file (.py)")


def law_name(case) -> str:
    """How a certificate names a case's law: its bundled name, or its law file's absolute path."""
    if case.name in bundled_names() and case.origin.startswith("derivations/"):
        return case.name
    return str(Path(case.origin).resolve())


def load_case(target: str) -> Case:
    """The one case ``target`` names (a file that declares several is an error naming them)."""
    cases = load_cases(target)
    if len(cases) != 1:
        raise DerivationError(f"{target!r} declares {len(cases)} cases ({', '.join(c.name for c in cases)}); "
                              "this command takes one: split the file")
    return cases[0]
