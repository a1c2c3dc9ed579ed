"""Closed-loop simulation through the generated functions.

:func:`dzsym.simulate.integrate.simulate` integrates a :class:`~dzsym.derive.closed_loop.ClosedLoop`
(fixed-step RK4 with exact projection, or CVODES for smooth laws) and returns a
:class:`~dzsym.simulate.integrate.Trajectory` of every state and output.
"""
