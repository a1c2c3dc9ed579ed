"""Closed-loop simulation through the generated functions.

:func:`simulate` integrates a :class:`~dzsym.derive.closed_loop.ClosedLoop` (fixed-step RK4 with
exact projection, or CVODES for smooth laws) and returns a :class:`Trajectory` of every state and
output. CasADi is imported only when a simulation runs.
"""

from __future__ import annotations

from dzsym.simulate.integrate import DEFAULT_LIMIT, METHODS, Trajectory, simulate

__all__ = ["DEFAULT_LIMIT", "METHODS", "Trajectory", "simulate"]
