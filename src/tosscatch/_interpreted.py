r"""Interpreted twins of numba kernels: the same functions run as plain Python.

A first call of a kernel that is not in numba's cache compiles it (seconds; the catch
planner's three groups 17 s on the 2-core development machine), while the planner's kernels
run as plain Python take about 0.1 s for a whole first plan (``NUMBA_DISABLE_JIT=1``, same
plan). :func:`twin` gives a kernel's plain-Python twin: the dispatcher's own function
(``py_func``: the same code object, so the same source lines and tracebacks) with globals
that are a copy of its module's in which every numba dispatcher is replaced by its twin, so
that the kernel and every kernel it calls run interpreted. Nothing another caller sees
changes: not numba, not ``sys.modules``, not the modules' namespaces (a twin's namespace is
a copy). :class:`tosscatch._warmup.BackgroundCompile` runs the twins while a child process
compiles the kernels.

A kernel reaching another kernel through a module attribute (``fast.cross_xyz`` with
``fast`` a module) would still call the compiled one; the project's kernels import the
functions themselves (``from tosscatch.lie.fast import cross_xyz``), and
``tests/test_interpreted.py`` checks that a plan through the twins compiles nothing.
"""

from __future__ import annotations

import functools
import types
from collections.abc import Callable
from typing import Any

import numpy as np
from numba.core.dispatcher import Dispatcher

#: Twin namespaces by ``id`` of the module globals they copy (kept with those globals, so
#: the ids stay valid), and twin functions by ``id`` of the dispatcher's ``py_func``.
_NAMESPACES: dict[int, tuple[dict[str, Any], dict[str, Any]]] = {}
_FUNCTIONS: dict[int, tuple[Callable[..., Any], Callable[..., Any]]] = {}


def twin(dispatcher: Dispatcher) -> Callable[..., Any]:
    """The plain-Python twin of ``dispatcher``, returning what the compiled kernel returns
    to Python: NumPy scalars boxed as Python's (numba returns a ``float``, not a
    ``numpy.float64``; ``json`` refuses a ``numpy.int64``), in tuples too."""
    inner = _twin(dispatcher)

    @functools.wraps(inner)
    def boxed(*args: Any, **kws: Any) -> Any:
        with np.errstate(all="ignore"):  # as compiled: no warnings on overflow or 0/0
            return _box(inner(*args, **kws))

    return boxed


def _box(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, tuple):
        return tuple(_box(v) for v in value)
    return value


def _twin(dispatcher: Dispatcher) -> Callable[..., Any]:
    """The plain-Python twin of ``dispatcher`` as its callers inside kernels see it (built
    once, then reused)."""
    func = dispatcher.py_func
    known = _FUNCTIONS.get(id(func))
    if known is not None:
        return known[1]
    namespace = _namespace(func.__globals__)
    made = types.FunctionType(
        func.__code__, namespace, func.__name__, func.__defaults__, func.__closure__
    )
    made.__kwdefaults__ = func.__kwdefaults__
    made.__qualname__ = func.__qualname__
    made.__doc__ = func.__doc__
    _FUNCTIONS[id(func)] = (func, made)
    return made


def _namespace(module_globals: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``module_globals`` with its dispatchers replaced by their twins."""
    known = _NAMESPACES.get(id(module_globals))
    if known is not None:
        return known[1]
    namespace = dict(module_globals)
    _NAMESPACES[id(module_globals)] = (module_globals, namespace)  # before the recursion:
    for name, value in module_globals.items():  # modules that import each other
        if isinstance(value, Dispatcher):
            namespace[name] = _twin(value)
    return namespace
