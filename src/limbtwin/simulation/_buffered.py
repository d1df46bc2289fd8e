"""Low-overhead evaluation of CasADi Functions with preallocated numpy buffers.

``Function.buffer()`` binds inputs and outputs to memory once; a call then costs a few
microseconds instead of the tens of microseconds of a regular call (which converts every
argument and result).  Results are views into the buffers: copy what you keep.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


class Buffered:
    """Call ``function`` on dense numeric arguments through bound buffers.

    Arguments are written into the input buffers (column-major order, as CasADi stores
    matrices); results are returned as numpy arrays shaped like the outputs (F order).
    A matrix input (more than one column) is written through a column-major view of its
    buffer shaped like the input, so that no per-call reshaping is needed.
    """

    __slots__ = ("function", "_buffer", "_trigger", "_args", "_targets", "_results", "_views")

    def __init__(self, function: ca.Function):
        self.function = function
        self._buffer, self._trigger = function.buffer()
        self._args = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self._results = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        for i, arg in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(arg))
        for i, res in enumerate(self._results):
            self._buffer.set_res(i, memoryview(res))
        # Where each argument is written: the flat buffer for scalars and vectors (numpy
        # broadcasts a scalar, copies a vector or a (n, 1) column as it is), a column-major
        # view shaped like the input for matrices.
        self._targets = []
        for i, arg in enumerate(self._args):
            rows, columns = function.size_in(i)
            self._targets.append(arg.reshape((rows, columns), order="F") if columns > 1 else arg)
        self._views = [
            res.reshape(function.size_out(i), order="F") for i, res in enumerate(self._results)
        ]

    def __call__(self, *args) -> list[np.ndarray]:
        for target, value in zip(self._targets, args, strict=True):
            try:
                target[...] = value
            except ValueError:  # e.g. a (n, 1) column for a vector input
                target[...] = np.ravel(value, order="F").reshape(target.shape, order="F")
        self._trigger()
        return self._views
