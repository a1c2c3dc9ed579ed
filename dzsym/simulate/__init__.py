"""Closed-loop simulation through the generated functions.

:func:`dzsym.simulate.integrate.simulate` integrates a :class:`~dzsym.derive.closed_loop.ClosedLoop`
(fixed-step RK4 with exact projection, or CVODES for smooth laws) and returns a
:class:`~dzsym.simulate.integrate.Trajectory` of every state and output.

This package is also the function: ``dzsym.simulate(loop, t_final=..., dt=...)`` calls
:func:`~dzsym.simulate.integrate.simulate` (Python sets the attribute ``dzsym.simulate`` to this
package once any of its modules is imported, so the public name and the package must be one object).
"""

from __future__ import annotations

import sys
import types

from dzsym.simulate.integrate import simulate as _simulate

__all__ = ["integrate", "plots", "python_control"]


class _CallablePackage(types.ModuleType):
    """The package, callable as :func:`dzsym.simulate.integrate.simulate`."""

    def __call__(self, *args, **kwargs):
        return _simulate(*args, **kwargs)


sys.modules[__name__].__class__ = _CallablePackage
