"""A closed loop as a python-control system: the generated right-hand side behind ``NonlinearIOSystem``.

Control engineers in Python already live in python-control (systems as objects,
``input_output_response``, ``linearize``). :func:`to_iosystem` hands them any closed loop, bundled
or their own, with the generated (by default compiled) right-hand side as the update function, the
named outputs as the output function, and every parameter of the loop (the design values, the
true plant and the dead zone ``b_r, b_l, m_r, m_l``) as a python-control parameter, so
``params={"b_r": 0.6}`` changes the dead zone of one simulation.

Notes
-----
The reference ``x_d(t)`` is part of the loop (it enters through time), so the system has no
inputs: call ``control.input_output_response(sys, T, initial_state=x0)`` (the input defaults to 0).
python-control integrates with ``scipy.integrate.solve_ivp``; projected estimates are clipped by
dzsym's RK4 step, which solve_ivp does not call, so for loops with projection use
:func:`dzsym.simulate.integrate.simulate` for simulation and python-control for analysis
(``linearize`` at a point inside the sets).
"""

from __future__ import annotations

import control
import numpy as np

from dzsym.codegen.functions import compiled_loop_functions, loop_functions

__all__ = ["to_iosystem"]


def to_iosystem(loop, *, compiled: bool = True, name: str | None = None) -> control.NonlinearIOSystem:
    """The closed loop as a ``control.NonlinearIOSystem`` with its parameters as python-control params.

    Parameters
    ----------
    loop : ClosedLoop
        ``case.loop`` of a bundled law or of a law file.
    compiled : bool
        Evaluate through the compiled C (``True``) or CasADi's virtual machine.
    name : str, optional
        The system's name (the loop's by default).

    Returns
    -------
    control.NonlinearIOSystem
        States named as the loop's, outputs its named outputs, no inputs, ``params`` every
        parameter of the loop by name with its default.

    Examples
    --------
    >>> import control, numpy as np                                   # doctest: +SKIP
    >>> from dzsym import load_case
    >>> loop = load_case("sato2005").loop                              # doctest: +SKIP
    >>> system = to_iosystem(loop)                                     # doctest: +SKIP
    >>> response = control.input_output_response(
    ...     system, np.linspace(0, 1, 101), initial_state=loop.initial_state)  # doctest: +SKIP
    """
    functions = compiled_loop_functions(loop) if compiled else loop_functions(loop)
    names = [str(p) for p in loop.parameters]

    def parameter_vector(params):
        return loop.parameter_vector({key: value for key, value in (params or {}).items() if key in names})

    def update(t, x, u, params):
        return np.asarray(functions.rhs(t, x, parameter_vector(params)), dtype=float).ravel()

    def output(t, x, u, params):
        return np.asarray(functions.outputs(t, x, parameter_vector(params)), dtype=float).ravel()

    return control.NonlinearIOSystem(
        update, output, inputs=0, outputs=list(functions.output_names), states=[str(s) for s in loop.states],
        params={key: float(value) for key, value in zip(names, loop.parameter_vector())},
        name=name or loop.name,
    )
