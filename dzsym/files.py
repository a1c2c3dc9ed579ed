"""Writing files without losing any: atomic replacement, folder installs that keep what is not ours, locks.

A file is written under a temporary name in its own folder and moved into place with
:func:`os.replace`, so a reader (or an interrupted run) sees the old file or the new one, never half
of one. A folder of generated files is built beside its target and installed file by file; files
the previous install did not write (a user's notes in ``generated/<law>/``) are left alone.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import signal
import tempfile
import threading
from pathlib import Path

from dzsym.errors import UnsafePathError

__all__ = ["atomic_write_bytes", "atomic_write_text", "deferred_interrupt", "exclusive_lock", "inside",
           "install_files"]


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary sibling and :func:`os.replace`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, partial = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".partial")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.replace(partial, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(partial)
        raise
    return path


def atomic_write_text(path, text: str) -> Path:
    """:func:`atomic_write_bytes` of UTF-8 text."""
    return atomic_write_bytes(path, text.encode("utf-8"))


@contextlib.contextmanager
def deferred_interrupt():
    """Hold back Ctrl-C (SIGINT) until the block ends, then raise it: for steps that must finish whole."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received = []
    previous = signal.signal(signal.SIGINT, lambda *_: received.append(True))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if received:
            raise KeyboardInterrupt


@contextlib.contextmanager
def exclusive_lock(path):
    """An exclusive advisory lock on ``path`` (created if missing), held for the block: one writer at a time."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a+") as stream:
        fcntl.flock(stream, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(stream, fcntl.LOCK_UN)


def inside(folder, name, *, source) -> Path:
    """``folder / name`` for a ``name`` read from a file (``source``, named in the error): only when it
    stays inside ``folder``.

    A name from a manifest or a results file is input, as much as an option is: it must be a relative
    path with no ``..`` and no NUL, and what it resolves to (symbolic links followed, in ``name`` or in
    the folders on the way) must lie inside ``folder``, so that removing or writing it can never touch
    a file elsewhere.

    Raises
    ------
    UnsafePathError
        Naming ``source`` and the entry.
    """
    folder = Path(folder)
    reason = None
    if not isinstance(name, str) or not name or "\0" in name:
        reason = "is not a file name"
    elif Path(name).is_absolute() or ".." in Path(name).parts:
        reason = "leaves the folder"
    else:
        base = folder.resolve()
        if not (folder / name).resolve().is_relative_to(base):
            reason = "leaves the folder (through a symbolic link)"
    if reason:
        raise UnsafePathError(f"{source} names {name!r}, which {reason} {str(folder)!r}: refused, nothing "
                              "removed or written; remove that entry or the file")
    return folder / name


def install_files(staging, target, *, written_before=()) -> list:
    """Move every file of the folder ``staging`` into ``target``, one :func:`os.replace` each.

    Files of ``target`` named in ``written_before`` (what the previous install wrote) that the new
    set lacks are removed; every other file of ``target`` is kept. Returns the names kept that the
    new set does not have (files this install did not write). ``staging`` is removed afterwards.
    """
    staging, target = Path(staging), Path(target)
    target.mkdir(parents=True, exist_ok=True)
    new = sorted(p.name for p in staging.iterdir() if p.is_file())
    # Every name to remove is checked before anything moves: a bad one removes nothing.
    stale = [inside(target, name, source=f"the list of files written before into {str(target)!r}")
             for name in sorted(set(written_before) - set(new))]
    with deferred_interrupt():
        for name in new:
            os.replace(staging / name, target / name)
        for path in stale:
            with contextlib.suppress(FileNotFoundError):
                path.unlink()
    shutil.rmtree(staging, ignore_errors=True)
    return sorted(p.name for p in target.iterdir() if p.is_file() and p.name not in new)
