"""Pictures of a run: the tracking error, the filtered error, the command and V against time.

Figures are :class:`matplotlib.figure.Figure` objects made without pyplot, so drawing one neither
needs a display nor changes the backend of a user's notebook.
"""

from __future__ import annotations

import io

__all__ = ["SIGNALS", "plot_run", "run_png"]

#: The signals a run's picture shows, those the run has, top to bottom.
SIGNALS = ("x_tilde_1", "s", "v", "V")


def plot_run(run, signals=SIGNALS) -> "matplotlib.figure.Figure":  # noqa: F821
    """A figure with one panel per signal of ``signals`` that ``run`` has."""
    from matplotlib.figure import Figure  # deferred: matplotlib is 0.4 s of every dzsym command's start-up

    keys = [key for key in signals if key in run]
    fig = Figure(figsize=(7, 1.8 * len(keys)))
    axes = fig.subplots(len(keys), 1, sharex=True, squeeze=False)
    for ax, key in zip(axes.flat, keys):
        ax.plot(run.t, run[key], lw=0.7)
        ax.set_ylabel(key)
    axes.flat[-1].set_xlabel("t [s]")
    fig.suptitle(run.name, fontsize=10)
    return fig


def run_png(run, *, dpi: int = 80) -> bytes:
    """:func:`plot_run` as PNG bytes."""
    buffer = io.BytesIO()
    plot_run(run).savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    return buffer.getvalue()
