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

__all__ = ["MAX_NAME_LENGTH", "atomic_write_bytes", "atomic_write_text", "deferred_interrupt", "exclusive_lock",
           "inside", "install_files", "require_safe_name"]

#: The longest name that becomes a folder or file name (``generate``'s ``DIR/<name>/`` and its staging
#: folder ``.<name>.staging-XXXXXXXX`` must both fit the 255 bytes most file systems allow).
MAX_NAME_LENGTH = 100


def require_safe_name(field: str, name, error=ValueError) -> str:
    """``name`` if it can become one path component inside a folder, else ``error`` naming ``field``.

    A safe name is a non-empty string of at most :data:`MAX_NAME_LENGTH` characters (UTF-8 bytes at most
    twice that), with no path separator, no control character, not ``.`` or ``..`` and not starting with
    ``.`` (dzsym's own temporary files do): it can never name a path outside the folder it is put in.
    """
    if not isinstance(name, str) or not name.strip():
        raise error(f"{field}={name!r} must be a non-empty string")
    if len(name) > MAX_NAME_LENGTH or len(name.encode("utf-8")) > 2 * MAX_NAME_LENGTH:
        raise error(f"{field}={name[:40]!r}... has {len(name)} characters; at most {MAX_NAME_LENGTH} (it names a "
                    "folder)")
    if "/" in name or "\\" in name or name.startswith(".") or any(ord(c) < 32 or ord(c) == 127 for c in name):
        raise error(f"{field}={name!r} must be a plain name (it names a folder): no '/', '\\', control "
                    "characters or leading '.'")
    return name


def _umask() -> int:
    """This process's umask, read without changing it where Linux says it (``/proc/self/status``)."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    current = os.umask(0o022)  # elsewhere: set and restore at once
    os.umask(current)
    return current


def _mode_for(path: Path) -> int:
    """The permission bits a rewrite of ``path`` keeps: the existing file's, or a new file's under the umask."""
    try:
        return path.stat().st_mode & 0o7777
    except FileNotFoundError:
        return 0o666 & ~_umask()


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary sibling and :func:`os.replace`.

    The file keeps the permissions of the one it replaces; a new file gets those of ``open(path, "w")``
    (0666 less the umask), not :func:`tempfile.mkstemp`'s 0600.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mode = _mode_for(path)
    handle, partial = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".partial")
    try:
        os.fchmod(handle, mode)  # mkstemp makes 0600: the file gets the mode it would have had written in place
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
