"""A solver query held to a wall-clock deadline in a forked child, for solvers whose own limit can slip.

cvc5's per-query time limit (``tlimit-per``) is checked between resource-consuming steps; inside
its coverings solver (``nl-cov``, the complete procedure for QF_NRA) a single polynomial computation
can run for minutes past it (a mutant of theorem 1 with ``k_d`` halved held two processes for more
than five minutes on a 20 s limit). A query asked through :func:`within_deadline` runs in a forked
child that is killed at the deadline, so a slipped limit costs the deadline and answers ``unknown``,
never a hang. The child starts from a copy of this process, solver context included; what it
learns is not copied back, which only matters to a context that is asked again (the fallback
asks each region once).
"""

from __future__ import annotations

import multiprocessing

from dzsym.interrupts import ignore_interrupt

__all__ = ["within_deadline", "DeadlineMissed"]


class DeadlineMissed(Exception):
    """The call ran past its deadline and its child was killed."""


def _child(call, writer) -> None:
    # Ctrl-C is the parent's to act on (a terminal sends it to the whole group): the parent stops
    # waiting and kills this child, whose own KeyboardInterrupt would come back as an error text.
    ignore_interrupt()
    try:
        writer.send((True, call()))
    except BaseException as error:  # noqa: BLE001 - whatever the call raised goes back to the parent as text
        writer.send((False, f"{type(error).__name__}: {error}"))
    finally:
        writer.close()


def within_deadline(call, seconds: float):
    """``call()``'s value, computed in a forked child that is killed after ``seconds`` of wall clock.

    Raises :class:`DeadlineMissed` at the deadline, and ``RuntimeError`` with the child's error text if
    the call raised (or the child died without an answer). Where ``fork`` is not available the call
    runs in this process, with only the solver's own limit.
    """
    if "fork" not in multiprocessing.get_all_start_methods():
        return call()
    context = multiprocessing.get_context("fork")
    reader, writer = context.Pipe(duplex=False)
    child = context.Process(target=_child, args=(call, writer))
    child.start()
    writer.close()
    try:
        if not reader.poll(seconds):
            raise DeadlineMissed(f"no answer within {seconds:g} s")
        try:
            finished, value = reader.recv()
        except EOFError:
            raise RuntimeError(f"the query's process ended with exit code {child.exitcode} and no answer") from None
        if not finished:
            raise RuntimeError(value)
        return value
    finally:
        if child.is_alive():
            child.kill()
        child.join()
        reader.close()
