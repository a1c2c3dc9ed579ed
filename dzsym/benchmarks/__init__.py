"""Benchmarks: dzsym's generated code against the usual Python way and against hand-written C.

``dzsym bench`` (:mod:`dzsym.cli.bench`) runs :func:`dzsym.benchmarks.runner.run_benchmarks` on the
laws that declare a :class:`~dzsym.derive.case.Benchmark` (a hand-written C RK4 of the same loop,
compiled at bench time by :mod:`dzsym.benchmarks.reference`). Nothing else in dzsym imports this package.
"""
