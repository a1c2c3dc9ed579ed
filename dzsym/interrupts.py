"""Ctrl-C that always stops a run: a SIGINT handler whose KeyboardInterrupt cannot be swallowed.

Python's own handler raises :class:`KeyboardInterrupt` wherever the main thread happens to be. When
that is inside a garbage-collector callback (hypothesis registers one to time its draws) or a
``__del__`` method, the interpreter prints ``Exception ignored in: ...`` and drops the exception: the
run goes on as if Ctrl-C had never been pressed. The handler :func:`install` puts in place raises only
where the exception will propagate; inside such a callback it has the interrupt delivered again
(:func:`_thread.interrupt_main`, from a timer thread) at the next bytecode
boundary after a few milliseconds, and again, until the callback has returned; there it raises. :func:`received` says whether a
Ctrl-C came, so a command that finishes anyway can still report the interrupt.
"""

from __future__ import annotations

import _thread
import concurrent.futures
import ctypes
import gc
import multiprocessing
import signal
import sys
import threading

__all__ = ["ProcessPool", "ignore_interrupt", "install", "is_interrupt", "raise_if_interrupted", "received", "uninstall"]

_state = {"received": 0, "installed": None, "pending": False, "redelivering": False}


def _swallowing_codes() -> set:
    """The code objects whose exceptions the interpreter reports as unraisable and drops."""
    codes = set()
    for callback in gc.callbacks:
        function = getattr(callback, "__func__", callback)
        code = getattr(function, "__code__", None)
        if code is not None:
            codes.add(code)
    return codes


def _inside_a_swallowing_call(frame) -> bool:
    codes = _swallowing_codes()
    while frame is not None:
        if frame.f_code in codes or frame.f_code.co_name == "__del__":
            return True
        frame = frame.f_back
    return False


#: How often a Ctrl-C held back from a swallowing call is delivered again while it waits (seconds).
REDELIVER_AFTER = 0.005


def _redeliver(signum: int) -> None:
    # From another thread, a moment later: asked from inside the handler, the interpreter would call the
    # handler again at once, inside itself. This reaches a loop that makes no calls.
    timer = threading.Timer(REDELIVER_AFTER, _again, args=(signum,))
    timer.daemon = True
    timer.start()


def _again(signum: int) -> None:
    if _state["pending"]:  # not delivered meanwhile (by _deliver): a late one would strike after the command
        _state["redelivering"] = True
        _thread.interrupt_main(signum)


def _deliver(frame, event, arg):
    """A profile function, set while a Ctrl-C waits: it raises at the first call or return outside a
    swallowing call (an exception raised here propagates into that frame, and the profile is unset)."""
    if not _state["pending"]:
        sys.setprofile(None)
        return
    if _inside_a_swallowing_call(frame):
        return
    _state["pending"] = False
    _state["received"] += 1
    sys.setprofile(None)
    raise KeyboardInterrupt


def _handler(signum, frame):
    if _state["redelivering"]:
        _state["redelivering"] = False
        if not _state["pending"]:  # the held-back Ctrl-C was delivered in between: this one is its echo
            return
    if _inside_a_swallowing_call(frame):
        _state["pending"] = True  # raised by _deliver when the callback has returned, or by a later delivery
        sys.setprofile(_deliver)
        _redeliver(signum)
        return
    _state["pending"] = False
    sys.setprofile(None) if sys.getprofile() is _deliver else None
    _state["received"] += 1
    raise KeyboardInterrupt


def install() -> bool:
    """Put :func:`_handler` in place of Python's default SIGINT handler (main thread only).

    A handler someone else installed (a notebook's, a test runner's) is left alone. Returns whether it
    was installed.
    """
    if threading.current_thread() is not threading.main_thread():
        return False
    current = signal.getsignal(signal.SIGINT)
    if current is _handler:
        return True
    if current is not signal.default_int_handler:
        return False
    signal.signal(signal.SIGINT, _handler)
    _state["installed"] = current
    return True


def uninstall() -> None:
    """Restore the handler :func:`install` replaced."""
    if _state["installed"] is not None and signal.getsignal(signal.SIGINT) is _handler \
            and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, _state["installed"])
        _state["installed"] = None


def received() -> int:
    """How many Ctrl-Cs the handler has received since it was installed."""
    return _state["received"]


def _disguised(error: BaseException) -> bool:
    seen = set()
    while error is not None and id(error) not in seen:
        seen.add(id(error))
        if isinstance(error, KeyboardInterrupt):
            return True
        # ctypes turns any exception raised while it converts a call's arguments into ArgumentError,
        # keeping only its name in the message ("argument 1: KeyboardInterrupt: ").
        if isinstance(error, ctypes.ArgumentError) and "KeyboardInterrupt" in str(error):
            return True
        error = error.__cause__ or error.__context__
    return False


def is_interrupt(error: BaseException, *, since: int) -> bool:
    """Whether ``error`` is a Ctrl-C in disguise (see :func:`raise_if_interrupted`)."""
    return received() != since or _disguised(error)


def raise_if_interrupted(error: BaseException, *, since: int) -> None:
    """Raise :class:`KeyboardInterrupt` (from ``error``) when ``error`` is a Ctrl-C in disguise.

    z3's bindings are ctypes, and a KeyboardInterrupt raised while ctypes converts a call's arguments
    comes out as ``ctypes.ArgumentError``; one raised in a ``try`` whose ``finally`` fails is replaced
    by the later error. Code that turns a failure into a verdict ("no crash loses a claim") calls this
    first, so that an interrupted claim stops the run instead of being reported as failed, and the run
    does not go on with a library the interrupt left half-updated (z3 then aborts on a reference
    count). ``since`` is :func:`received` when the guarded work began: any Ctrl-C the handler took
    since then counts, whatever the exception became.
    """
    if is_interrupt(error, since=since):
        raise KeyboardInterrupt from error


def ignore_interrupt() -> None:
    """A pool worker's initializer: Ctrl-C is the parent's to act on (it ends the workers); a worker's
    own KeyboardInterrupt would only print its traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class ProcessPool:
    """A process pool whose workers ignore Ctrl-C and are ended, not waited for, when the block is left by
    an exception (an interrupt): ``with ProcessPool(jobs, context) as executor: ...``."""

    def __init__(self, jobs: int, context=None):
        self.jobs, self.context = jobs, context

    def __enter__(self) -> concurrent.futures.ProcessPoolExecutor:
        self.before = set(multiprocessing.active_children())
        self.executor = concurrent.futures.ProcessPoolExecutor(max_workers=self.jobs, mp_context=self.context,
                                                               initializer=ignore_interrupt)
        return self.executor

    def __exit__(self, kind, value, traceback):
        if kind is None:
            self.executor.shutdown(wait=True)
            return False
        # Interrupted (or failed): end this pool's workers now rather than wait for their work.
        self.executor.shutdown(wait=False, cancel_futures=True)
        workers = set(multiprocessing.active_children()) - self.before
        for process in workers:
            process.terminate()
        for process in workers:
            process.join(timeout=5)
        return False
