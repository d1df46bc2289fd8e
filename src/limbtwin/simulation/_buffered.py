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
    """

    __slots__ = ("function", "_buffer", "_trigger", "_args", "_results", "_views")

    def __init__(self, function: ca.Function):
        self.function = function
        self._buffer, self._trigger = function.buffer()
        self._args = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self._results = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        for i, arg in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(arg))
        for i, res in enumerate(self._results):
            self._buffer.set_res(i, memoryview(res))
        self._views = [
            res.reshape(function.size_out(i), order="F") for i, res in enumerate(self._results)
        ]

    def __call__(self, *args) -> list[np.ndarray]:
        for buffer, value in zip(self._args, args, strict=True):
            if np.ndim(value) > 1:
                buffer[:] = np.ravel(value, order="F")
            else:
                buffer[:] = value
        self._trigger()
        return self._views
