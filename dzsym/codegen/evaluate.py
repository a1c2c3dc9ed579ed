"""Call a CasADi Function on NumPy arrays and get NumPy arrays back, without CasADi's DM conversion.

Converting a ``casadi.DM`` to NumPy (``np.asarray(dm)``, ``dm.full()``) costs ~90 ns per entry in
CasADi 3.8, more than an RK4 step per stored state: a 500,000-step trajectory of 6 states spends
~0.3 s in the conversion alone. :func:`evaluate` uses ``Function.buffer()`` instead: the Function
reads its inputs from, and writes its outputs straight into, NumPy arrays.

Examples
--------
>>> import casadi, numpy as np
>>> x = casadi.SX.sym("x", 2)
>>> f = casadi.Function("f", [x], [2 * x, casadi.repmat(x, 1, 3)], ["x"], ["y", "Y"])
>>> y, Y = evaluate(f, np.array([1.0, 2.0]))
>>> y.ravel().tolist(), Y.shape, Y[:, 2].tolist()
([2.0, 4.0], (2, 3), [1.0, 2.0])
"""

from __future__ import annotations

import numpy as np

from dzsym.errors import CodegenError

__all__ = ["evaluate"]


def _dense_input(function, i: int, value) -> np.ndarray:
    expected = function.numel_in(i)
    array = np.ascontiguousarray(np.asarray(value, dtype=float).ravel(order="F"))
    if array.size == 1 and expected > 1:
        array = np.full(expected, float(array[0]))
    if array.size != expected:
        raise CodegenError(f"{function.name()}: input {function.name_in(i)!r} has {array.size} entries; "
                           f"expected {expected} ({function.size1_in(i)}x{function.size2_in(i)})")
    return array


def evaluate(function, *args) -> tuple:
    """``function(*args)`` with NumPy inputs and outputs, through ``Function.buffer()``.

    Parameters
    ----------
    function : casadi.Function
        Dense inputs and outputs (every dzsym Function has them).
    *args : array_like
        One per input; a scalar fills a whole input; matrices are read column-major (CasADi's order).

    Returns
    -------
    tuple of ndarray
        One per output, of the output's shape (``(n, m)``, Fortran-ordered; a column ``(n, 1)``).

    Raises
    ------
    CodegenError
        A wrong number of arguments, an input of the wrong size, a sparse input or output, or a
        Function that reports a failed evaluation.
    """
    if len(args) != function.n_in():
        raise CodegenError(f"{function.name()} takes {function.n_in()} inputs {function.name_in()}; got {len(args)}")
    for kind, count, sparsity in (("input", function.n_in(), function.sparsity_in),
                                  ("output", function.n_out(), function.sparsity_out)):
        for i in range(count):
            if not sparsity(i).is_dense():
                raise CodegenError(f"{function.name()}: {kind} {i} is sparse; evaluate() needs dense ones")
    inputs = [_dense_input(function, i, a) for i, a in enumerate(args)]
    outputs = [np.empty((function.size2_out(i), function.size1_out(i))).T for i in range(function.n_out())]
    buffer, run = function.buffer()
    for i, array in enumerate(inputs):
        buffer.set_arg(i, memoryview(array))
    for i, array in enumerate(outputs):
        buffer.set_res(i, memoryview(array.T.reshape(-1)))  # the transpose of an F-ordered array: a C-ordered view
    run()
    if buffer.ret() != 0:
        raise CodegenError(f"{function.name()} failed (return code {buffer.ret()})")
    return tuple(outputs)
