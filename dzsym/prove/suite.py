"""Verifying every claim of a set of cases, or the claims a selector picks among them."""

from __future__ import annotations

import multiprocessing

from dzsym import interrupts
from dzsym.errors import DerivationError
from dzsym.prove.chain import chain_order, decide_chain
from dzsym.prove.check import ClaimDecision, ProverSettings, prove_claim
from dzsym.prove.parallel import decide_in_pool
from dzsym.prove.squares import squares_verdict
from dzsym.status import UNKNOWN, combine_status, exit_code

__all__ = ["claims_of", "select_claims", "summary_exit_code", "ultimate_bound", "verify", "verify_case"]


def claims_of(cases) -> list:
    """``(derivation, claim)`` for every claim of every case, in declaration order."""
    return [pair for case in cases for pair in case.claims]


def select_claims(cases, selector: str | None = None) -> list:
    """The ``(derivation, claim)`` pairs of ``cases`` whose derivation name or claim id is ``selector``.

    ``None`` selects every claim; a selector that matches nothing is an error listing the claims.
    """
    pairs = claims_of(cases)
    if selector is None:
        return pairs
    chosen = [(d, c) for d, c in pairs if selector in (d.name, c.id)]
    if not chosen:
        ids = ", ".join(sorted({c.id for _, c in pairs}))
        raise DerivationError(f"no derivation or claim {selector!r}; the claims are {ids}")
    return chosen


def verify(pairs, *, settings: ProverSettings | None = None, progress=None, jobs: int = 1) -> list:
    """Decide each ``(derivation, claim)``; ``progress(verdict)`` is called after each.

    Each claim is decided on its own: one that the provers fail on is the verdict ``error``
    (see :func:`~dzsym.prove.check.prove_claim`) and the others go on. With ``jobs > 1`` the claims'
    regions are decided in that many forked processes (:mod:`dzsym.prove.parallel`), with the same
    verdicts; they come back in the order of ``pairs``. Proved blocks are shared between claims.

    An ultimate-boundedness claim (its bound holds the candidate ``V`` itself, ``V' <= -c V + d``) is
    first decided by completing the square (:mod:`dzsym.prove.squares`), and so is any claim the
    provers leave unknown; a chained claim (``Claim(follows=...)``) is decided from its links
    (:mod:`dzsym.prove.chain`), links first.
    """
    pairs = list(pairs)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise DerivationError(f"jobs={jobs!r} must be an integer >= 1")
    ordered = chain_order(pairs)
    decided, reported = {}, set()
    interrupts_before = interrupts.received()

    def finish(derivation, claim, verdict, wanted):
        decided[(id(derivation), claim.id)] = verdict
        if wanted and progress is not None and id(verdict) not in reported:
            progress(verdict)

    def early(verdict):  # reported as it comes, unless completing the square may still decide it
        if progress is not None and verdict.verdict != UNKNOWN:
            reported.add(id(verdict))
            progress(verdict)

    direct = []
    for derivation, claim, wanted in ordered:
        if claim.follows:
            continue
        verdict = squares_verdict(derivation, claim, settings) if ultimate_bound(derivation, claim) else None
        if verdict is not None:
            finish(derivation, claim, verdict, wanted)
        else:
            direct.append((derivation, claim, wanted))
    for (derivation, claim, wanted), verdict in zip(direct, _decide([(d, c) for d, c, _ in direct], settings, jobs, early)):
        if verdict.verdict == UNKNOWN:
            verdict = squares_verdict(derivation, claim, settings, before=f"{verdict.method}; {verdict.note}") or verdict
        finish(derivation, claim, verdict, wanted)
    for derivation, claim, wanted in ordered:
        if claim.follows:
            links = {link: decided[(id(derivation), link)] for link in claim.follows}
            try:
                verdict = decide_chain(derivation, claim, links, settings)
            except Exception as error:  # noqa: BLE001 - no crash loses a claim, as in prove_claim
                interrupts.raise_if_interrupted(error, since=interrupts_before)
                verdict = ClaimDecision(derivation, claim, settings or ProverSettings()).failed(
                    " ".join(f"{type(error).__name__}: {error}".split()))
            finish(derivation, claim, verdict, wanted)
    return [decided[(id(d), c.id)] for d, c in pairs]


def _decide(pairs, settings, jobs, progress) -> list:
    """The provers on each claim, in this process or in ``jobs`` forked ones."""
    if jobs > 1 and pairs and "fork" in multiprocessing.get_all_start_methods():
        return decide_in_pool(pairs, settings, jobs=jobs, progress=progress)
    verdicts, proved_blocks = [], set()
    for derivation, claim in pairs:
        verdicts.append(prove_claim(derivation, claim, settings, proved_blocks=proved_blocks))
        progress(verdicts[-1])
    return verdicts


def ultimate_bound(derivation, claim) -> bool:
    """Whether ``claim`` bounds ``V'`` by an expression of ``V`` itself (``V' <= -c V + d``)."""
    lyapunov = derivation.lyapunov
    return claim.lhs is None and not lyapunov.is_number and claim.bound.has(lyapunov)


def summary_exit_code(verdicts) -> int:
    """0 when every claim passes, 1 when any fails (refuted, or proved where refutation was expected,
    vacuous, an error), 2 when some are unknown and none fails, or when there is no claim at all
    (:data:`dzsym.status.EXIT_CODES`)."""
    if not verdicts:
        return exit_code(UNKNOWN)
    return exit_code(combine_status(v.status for v in verdicts))


def verify_case(case, *, settings: ProverSettings | None = None, progress=None, jobs: int = 1) -> list:
    """Decide every claim of a case (or of each case of a sequence); returns the verdicts."""
    cases = case if isinstance(case, (list, tuple)) else [case]
    return verify(claims_of(cases), settings=settings, progress=progress, jobs=jobs)
