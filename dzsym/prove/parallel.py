"""Deciding claims across a pool of processes, region by region, with one cache of proved blocks.

Notes
-----
Each claim is a :class:`~dzsym.prove.check.ClaimDecision`: a worker prepares it (premises, sympy,
the region split), then every region is a task of its own, and the falsifier's cross-check after a
proof is one more, so that a long claim spreads over every core. Tasks go out longest claim first
(most switches, then largest residual), in region order within a claim (one at a time for a claim
expected to be refuted), at most one per worker at a time: each carries the digests of the blocks
proved so far (:func:`~dzsym.prove.check.block_key`) and brings back those it proved, so no block is
proved twice once its proof is known. The claim's decision travels pickled once and is kept by each
worker that meets it.

The verdicts are the serial ones: each region is decided in its own solver contexts whichever
worker takes it (a claim under ``certify``, whose regions share a cvc5 context, is one task), and
:meth:`~dzsym.prove.check.ClaimDecision.conclude` reads the results in region order up to the first
refuted region, re-evaluating its counterexample on the original residual in this process; regions
after it are not waited for (pending ones are dropped).

Workers are forked, ignore Ctrl-C, and are ended by this process when it is interrupted (the
interrupt is raised again once they are gone). When a worker dies, the tasks it may have held are
run again one at a time in a fresh pool: a task that kills its process alone makes its claim the
verdict ``error``, and every other claim goes on.
"""

from __future__ import annotations

import concurrent.futures
import heapq
import multiprocessing
import pickle
from concurrent.futures.process import BrokenProcessPool

import sympy as sp

from dzsym.derive.derivation import REFUTED
from dzsym import interrupts
from dzsym.interrupts import ProcessPool
from dzsym.model.semantics import SPLITTABLE
from dzsym.prove.check import ClaimDecision, ProverSettings, prove_claim

__all__ = ["decide_in_pool"]

#: The claims a forked worker prepares: set before the pool forks, read by index.
_CLAIMS: list = []
#: A worker's copy of each claim's decision, by claim index (filled as it meets them).
_DECISIONS: dict = {}

_PREPARE, _REGION, _CROSS_CHECK = 0, 1, 2


def _reason(error) -> str:
    """An exception as one line."""
    return " ".join(f"{type(error).__name__}: {error}".split())


def _prepare(index: int):
    derivation, claim, settings = _CLAIMS[index]
    if settings.certify:  # its regions share a cvc5 context: decided here, in order (see ClaimDecision)
        return prove_claim(derivation, claim, settings), None
    decision = ClaimDecision(derivation, claim, settings)
    try:
        decision.prepare()
    except Exception as error:  # noqa: BLE001 - the claim's failure, not the pool's: an error verdict for it alone
        return decision.failed(_reason(error)), None
    if decision.final is not None:
        return decision.final, None
    _DECISIONS[index] = decision
    return None, pickle.dumps(decision)


def _decision(index: int, payload: bytes) -> ClaimDecision:
    if index not in _DECISIONS:
        _DECISIONS[index] = pickle.loads(payload)
    return _DECISIONS[index]


def _decide_region(index: int, payload: bytes, region: int, proved_blocks: frozenset):
    try:
        return _decision(index, payload).decide_region(region, set(proved_blocks)), None
    except Exception as error:  # noqa: BLE001 - reported as the claim's error verdict
        return None, _reason(error)


def _cross_check(index: int, payload: bytes):
    try:
        return _decision(index, payload).cross_check(), None
    except Exception as error:  # noqa: BLE001 - reported as the claim's error verdict
        return None, _reason(error)


class _Claim:
    """This process's account of one claim: its decision, the results so far, its verdict when known."""

    def __init__(self, rank: int):
        self.rank = rank
        self.decision: ClaimDecision | None = None
        self.payload = b""
        self.results: dict = {}
        self.cross = None
        self.first_refuted: int | None = None
        self.verdict = None

    @property
    def one_at_a_time(self) -> bool:
        """A claim expected to be refuted most likely stops at an early region: deciding the regions after
        the one in flight would mostly be work thrown away, so its regions go out one at a time."""
        return self.decision is not None and self.decision.claim.expect == REFUTED

    def needs(self, kind: int, region: int) -> bool:
        """Whether a task still matters to the verdict."""
        if self.verdict is not None:
            return False
        if kind == _REGION:
            return self.first_refuted is None or region < self.first_refuted
        if kind == _CROSS_CHECK:
            return self.first_refuted is None
        return True

    def ready(self) -> bool:
        """Every result the verdict needs is in."""
        if self.first_refuted is not None:
            return all(i in self.results for i in range(self.first_refuted))
        count = len(self.decision.regions)
        if len(self.results) < count:
            return False
        proved = all(r.outcome.verdict == "proved" for r in self.results.values())
        return self.cross is not None or not proved or not self.decision.settings.cross_check


class _Schedule:
    """The tasks not yet sent, best first: longest claim, then preparation before regions, in region order."""

    def __init__(self):
        self._heap: list = []

    def add(self, rank: int, kind: int, claim: int, region: int = 0):
        heapq.heappush(self._heap, (rank, kind, region, claim))

    def pop(self, claims, busy=frozenset()):
        """The best task that still matters, of a claim not in ``busy``; ``None`` if there is none."""
        held, found = [], None
        while self._heap and found is None:
            entry = heapq.heappop(self._heap)
            _, kind, region, claim = entry
            if not claims[claim].needs(kind, region):
                continue
            if claim in busy:
                held.append(entry)
            else:
                found = kind, claim, region
        for entry in held:
            heapq.heappush(self._heap, entry)
        return found

    def __bool__(self):
        return bool(self._heap)


def _expected_work(derivation, claim):
    """A sort key, longest first: the regions grow with the switches (sat, sign, projections), then the size."""
    residual = derivation.residual(claim)
    switches = {node for node in sp.preorder_traversal(residual) if isinstance(node, SPLITTABLE)}
    return -len(switches), -sp.count_ops(residual)


def decide_in_pool(pairs, settings: ProverSettings | None = None, *, jobs: int, progress=None) -> list:
    """The verdict of each ``(derivation, claim)``, decided in ``jobs`` forked processes; in the order of ``pairs``.

    ``progress(verdict)`` is called as each claim is decided. The verdicts are those of
    :func:`~dzsym.prove.check.prove_claim` (see the module notes); a claim's ``seconds`` is the time
    its own tasks took, summed over the workers.
    """
    settings = settings or ProverSettings()
    pairs = list(pairs)
    order = sorted(range(len(pairs)), key=lambda i: _expected_work(*pairs[i]))
    claims = [None] * len(pairs)
    schedule = _Schedule()
    for rank, index in enumerate(order):
        claims[index] = _Claim(rank)
        schedule.add(rank, _PREPARE, index)
    _CLAIMS[:] = [(d, c, settings) for d, c in pairs]
    _DECISIONS.clear()
    try:
        _run(claims, schedule, settings, jobs, progress)
    finally:
        _CLAIMS.clear()
    return [claim.verdict for claim in claims]


def _run(claims, schedule, settings, jobs, progress):
    proved_blocks: set = set()
    suspects: list = []  # tasks in flight when a worker died: each is run again alone
    interrupts_before = interrupts.received()
    context = multiprocessing.get_context("fork")

    def finish(index, verdict):
        claims[index].verdict = verdict
        if progress is not None:
            progress(verdict)

    def submit(executor, task):
        kind, index, region = task
        claim = claims[index]
        if kind == _PREPARE:
            return executor.submit(_prepare, index)
        if kind == _REGION:
            return executor.submit(_decide_region, index, claim.payload, region, frozenset(proved_blocks))
        return executor.submit(_cross_check, index, claim.payload)

    def receive(task, answer):
        kind, index, region = task
        claim = claims[index]
        if not claim.needs(kind, region):
            return
        result, extra = answer
        if kind == _PREPARE:
            if result is not None:
                return finish(index, result)
            claim.decision, claim.payload = pickle.loads(extra), extra
            for number in range(len(claim.decision.regions)):
                schedule.add(claim.rank, _REGION, index, number)
            if settings.cross_check and not claim.one_at_a_time:  # beside the regions: it is needed when they hold
                schedule.add(claim.rank, _CROSS_CHECK, index)
        elif result is None:
            return finish(index, claim.decision.failed(extra))
        elif kind == _REGION:
            claim.results[region] = result
            proved_blocks.update(result.proved_blocks)
            if result.outcome.verdict == REFUTED and (claim.first_refuted is None or region < claim.first_refuted):
                claim.first_refuted = region
            if claim.one_at_a_time and settings.cross_check and len(claim.results) == len(claim.decision.regions) \
                    and all(r.outcome.verdict == "proved" for r in claim.results.values()):
                schedule.add(claim.rank, _CROSS_CHECK, index)
        else:
            claim.cross = result
        if claim.ready():
            needed = [claim.results[i] for i in sorted(claim.results)
                      if claim.first_refuted is None or i <= claim.first_refuted]
            try:
                verdict = claim.decision.conclude(needed, claim.cross)
            except Exception as error:  # noqa: BLE001 - the claim's failure: an error verdict for it alone
                interrupts.raise_if_interrupted(error, since=interrupts_before)
                verdict = claim.decision.failed(_reason(error))
            finish(index, verdict)

    def failed(task, reason):
        kind, index, region = task
        claim = claims[index]
        if claim.needs(kind, region):
            derivation, claim_, _ = _CLAIMS[index]
            finish(index, (claim.decision or ClaimDecision(derivation, claim_, settings)).failed(reason))

    def crashed(task, error):
        failed(task, f"a prover process died while deciding this claim ({_reason(error) or 'no reason given'})")

    def fill(executor, in_flight) -> bool:
        """Send tasks while workers are free (a suspect only alone); ``False`` when the pool is broken."""
        while not any(alone for _, alone in in_flight.values()):
            if suspects:
                if in_flight:
                    return True
                task, alone = suspects.pop(0), True
            else:
                busy = {t[1] for t, _ in in_flight.values() if claims[t[1]].one_at_a_time}
                task, alone = (schedule.pop(claims, busy) if len(in_flight) < jobs else None), False
                if task is None:
                    return True
            try:
                in_flight[submit(executor, task)] = (task, alone)
            except BrokenProcessPool:  # not sent: it goes back where it came from
                if alone:
                    suspects.insert(0, task)
                else:
                    schedule.add(claims[task[1]].rank, task[0], task[1], task[2])
                return False
        return True

    while True:
        with ProcessPool(jobs, context) as executor:
            in_flight: dict = {}
            broken = False
            while True:
                broken = broken or not fill(executor, in_flight)
                if not in_flight:
                    break
                done, _ = concurrent.futures.wait(in_flight, return_when=concurrent.futures.FIRST_COMPLETED)
                for future in done:
                    task, alone = in_flight.pop(future)
                    try:
                        answer = future.result()
                    except BrokenProcessPool as error:
                        broken = True
                        if alone:
                            crashed(task, error)
                        else:
                            suspects.append(task)
                        continue
                    except Exception as error:  # noqa: BLE001 - a task or its answer did not pickle: its claim fails
                        failed(task, f"a prover task failed to travel between processes ({_reason(error)})")
                        continue
                    receive(task, answer)
        if not broken:
            break
    for index, claim in enumerate(claims):  # never a hole in the verdicts, whatever went wrong above
        if claim.verdict is None:
            derivation, claim_, _ = _CLAIMS[index]
            finish(index, (claim.decision or ClaimDecision(derivation, claim_, settings)).failed(
                "internal error: the pool ended before this claim was decided"))
