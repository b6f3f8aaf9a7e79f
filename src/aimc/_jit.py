"""Compiling the batch kernels: every kernel exists in a serial and a multi-threaded build.

Kernels loop over the batch with ``prange``; the serial build treats it as ``range``. Threads pay
off only for large batches (starting them costs microseconds), so callers pick a build with
:func:`pick`. Both builds are cached on disk by numba; the parallel one is compiled from a
renamed copy of the function so that the two cache entries do not collide.

No kernel takes fast-math licences (reassociation, contraction into fused multiply-adds): with
them LLVM may round a kernel differently when it is inlined into a caller, such as the compiled
landing loop, than when it is called on its own or loaded from numba's cache, and a landing's
numbers would depend on the path and the process that flew it. Without them both paths round
alike, bit for bit. The flight model's RK4 kernel alone is 8 % slower for it, a landing
2–3 % (``make bench``, docs/benchmarks.md).
"""

from __future__ import annotations

import math
import types
from contextlib import contextmanager

import numba
from numba import njit, vectorize

#: Batches at least this large use the multi-threaded build.
PARALLEL_BATCH = 2048


def _renamed(fn, name):
    copy = types.FunctionType(fn.__code__, fn.__globals__, name, fn.__defaults__, fn.__closure__)
    copy.__qualname__ = name
    copy.__doc__ = fn.__doc__
    return copy


class Kernel:
    """A batch kernel with ``serial`` and ``parallel`` builds; calling it runs the serial one."""

    def __init__(self, fn):
        self.py_func = fn
        self.serial = njit(cache=True)(fn)
        self.parallel = njit(cache=True, parallel=True)(
            _renamed(fn, fn.__name__ + "_parallel"))
        self.__doc__ = fn.__doc__

    def __call__(self, *args):
        return self.serial(*args)

    def pick(self, batch: int):
        """The build to use for a batch of ``batch`` members."""
        return self.parallel if batch >= PARALLEL_BATCH else self.serial


def kernel(fn):
    """Decorator: compile ``fn`` as a :class:`Kernel`."""
    return Kernel(fn)


@contextmanager
def threads(n: int):
    """numba's thread count ``n`` for the block, the caller's given back after it. numba keeps
    the count per thread, so this acts on the calling thread only."""
    before = numba.get_num_threads()
    numba.set_num_threads(n)
    try:
        yield
    finally:
        numba.set_num_threads(before)


# -- elementwise functions shared by the object path and the compiled loop ---------------------
# numpy's own float64 exp and arctan2 may dispatch to SIMD implementations (AVX-512 SVML on
# processors that have it) that round differently from the C library's, which compiled code
# calls; the object path calls these ufuncs instead, so that both paths round alike on every
# processor. Each is the plain numpy ufunc that numba builds around the compiled function (its
# ``.ufunc``): called from Python it costs what numpy's own does, a third of numba's wrapper.


@vectorize(["float64(float64)"], cache=True)
def _exp(x):
    return math.exp(x)


@vectorize(["float64(float64, float64)"], cache=True)
def _atan2(y, x):
    return math.atan2(y, x)


#: e^x, elementwise, as compiled code computes it (a numpy ufunc: ``out=`` and broadcasting).
exp = _exp.ufunc
#: The angle of (x, y) in (−π, π], elementwise, as compiled code computes it.
atan2 = _atan2.ufunc
