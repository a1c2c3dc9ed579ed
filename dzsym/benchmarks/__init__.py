"""Benchmarks: dzsym's generated code against the usual Python way and against hand-written C.

``dzsym bench`` (:mod:`dzsym.benchmarks.command`) runs :func:`~dzsym.benchmarks.runner.run_benchmarks`;
the hand-written C references live in ``reference/`` and are compiled at bench time
(:mod:`dzsym.benchmarks.reference`). Nothing here is imported by the rest of dzsym.
"""

from __future__ import annotations

__all__ = ["FULL", "QUICK", "BenchConfig", "run_benchmarks"]


def __getattr__(name):  # keeps ``import dzsym.benchmarks`` (and the CLI) light
    if name in __all__:
        from dzsym.benchmarks import runner

        return getattr(runner, name)
    raise AttributeError(f"module 'dzsym.benchmarks' has no attribute {name!r}")
