"""Pictures of a run: the tracking error, the filtered error, the command and V against time.

Figures are :class:`matplotlib.figure.Figure` objects made without pyplot, so drawing one neither
needs a display nor changes the backend of a user's notebook.
"""

from __future__ import annotations

import io
from pathlib import Path

from dzsym.errors import ModelError
from dzsym.files import atomic_write_bytes

__all__ = ["SIGNALS", "plot_formats", "plot_path", "plot_run", "run_png", "save_plot"]

#: The signals a run's picture shows, those the run has, top to bottom. A multi-input loop has one
#: signal per joint or channel (``q_tilde_1``, ``q_tilde_2``, ``s_1``, ...): each name without its
#: ``_j`` is a panel with every ``name_j`` the run has.
SIGNALS = ("x_tilde_1", "q_tilde", "s", "v", "V")


def _panel(run, key) -> list:
    """The run's signals in ``key``'s panel: ``key`` itself, or ``key_1``, ``key_2``, ... (one per joint)."""
    if key in run:
        return [key]
    found, j = [], 1
    while f"{key}_{j}" in run:
        found.append(f"{key}_{j}")
        j += 1
    return found


def plot_run(run, signals=SIGNALS) -> "matplotlib.figure.Figure":  # noqa: F821
    """A figure with one panel per signal of ``signals`` that ``run`` has (one curve per joint)."""
    from matplotlib.figure import Figure  # deferred: matplotlib is 0.4 s of every dzsym command's start-up

    panels = [(key, _panel(run, key)) for key in signals]
    panels = [(key, names) for key, names in panels if names]
    fig = Figure(figsize=(7, 1.8 * len(panels)))
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)
    for ax, (key, names) in zip(axes.flat, panels):
        for name in names:
            ax.plot(run.t, run[name], lw=0.7, label=name)
        ax.set_ylabel(key)
        if len(names) > 1:
            ax.legend(loc="upper right", fontsize=7)
    axes.flat[-1].set_xlabel("t [s]")
    fig.suptitle(run.name, fontsize=10)
    return fig


def plot_formats() -> dict:
    """``{extension: description}`` of the formats matplotlib writes (``png``, ``pdf``, ``svg``, ...)."""
    from matplotlib.backend_bases import FigureCanvasBase  # deferred, as in plot_run

    return dict(FigureCanvasBase.get_supported_filetypes())


def plot_path(field: str, path) -> Path:
    """``path`` if its extension names a format matplotlib writes, else a ModelError naming ``field``.

    A path without an extension is refused rather than completed (matplotlib would write ``PATH.png``,
    another file than the one named).
    """
    path = Path(path)
    formats = plot_formats()
    extension = path.suffix[1:].lower()
    if not extension:
        raise ModelError(f"{field} {str(path)!r} has no extension: name the format, e.g. {str(path)!r}.png "
                         f"(known: {', '.join(sorted(formats))})")
    if extension not in formats:
        raise ModelError(f"{field} {str(path)!r}: matplotlib cannot write .{extension} files; use one of "
                         f"{', '.join(sorted(formats))}")
    return path


def save_plot(run, path, *, dpi: int = 110) -> bool:
    """Write :func:`plot_run` of ``run`` to ``path`` in the format of its extension, atomically.

    An existing file is replaced whole (keeping its permissions), never left half-written. Returns
    whether a file was replaced.
    """
    path = plot_path("plot", path)
    buffer = io.BytesIO()
    plot_run(run).savefig(buffer, format=path.suffix[1:].lower(), dpi=dpi, bbox_inches="tight")
    replaced = path.exists()
    atomic_write_bytes(path, buffer.getvalue())
    return replaced


def run_png(run, *, dpi: int = 80) -> bytes:
    """:func:`plot_run` as PNG bytes."""
    buffer = io.BytesIO()
    plot_run(run).savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    return buffer.getvalue()
