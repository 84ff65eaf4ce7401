r"""Compiling the numba kernels of a pizza run ahead of it, into numba's on-disk cache.

A fresh environment compiles every kernel on its first call: the kernels a default
``tosscatch pizza`` calls (and the numba functions they call, compiled into each kernel's
module) take over a minute of CPU time on the 2-core development machine (:data:`_COST`, each
group's measured time); :data:`GROUPS` holds those and the workspace ball's window.
Compiled once, they are cached on disk (numba's ``cache=True``: ``__pycache__`` beside each
kernel's file, numba's user-wide cache where that is not writable, or ``NUMBA_CACHE_DIR``)
and later processes only load them. This module moves that
compilation off a run's critical path in two ways:

- :func:`warm_up` (``tosscatch warmup``) compiles every kernel in parallel child processes,
  once after install;
- :class:`BackgroundCompile` compiles the catch planner's kernels in one child process while
  this one works; the first planner call waits for the child, then loads the kernels from the
  cache (or compiles them itself if the child failed). With ``interpreted=True``
  (``tosscatch plan``, ``tosscatch pizza``) the planner's calls do not wait: until the child
  ends they run the kernels' interpreted twins (:mod:`tosscatch._interpreted`; a first plan
  in about 0.1 s instead of a 17 s compile), then the compiled kernels from the cache.

Each kernel is compiled for the one signature its callers pass (:data:`GROUPS`, the types a
default run's calls have; ``tests/test_warmup.py`` checks that a run after the warm-up
compiles nothing). A child is ``python -m tosscatch._warmup GROUP ...`` in its own session
(a terminal's Ctrl-C reaches only this process, which stops the children). Numba writes each
cache file to a temporary name and renames it into place, and a cache entry whose data file
is missing is compiled again, so a child stopped at any point leaves a usable cache.

Three numba internals are used, all stable since numba 0.49: a dispatcher's ``_cache`` (its
``FunctionCache``; :class:`BackgroundCompile` wraps it so that the first load waits for the
child), that cache's index (:func:`is_cached`), and the dispatcher's miss path
``_compile_for_args`` (which numba's C dispatcher looks up on the dispatcher for argument
types it has no compiled code for, and whose result it calls; the interpreted mode sets it on
the planner's dispatchers while the child compiles).
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import json
import logging
import os
import queue
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from types import TracebackType
from typing import Any

from numba.core import event, types

try:
    import fcntl
except ImportError:  # no file locks (Windows): each process starts its own child
    fcntl = None  # type: ignore[assignment]

_log = logging.getLogger(__name__)

_f8, _i8, _b1 = types.float64, types.int64, types.boolean
_A1, _A2, _A3 = types.float64[::1], types.float64[:, ::1], types.float64[:, :, ::1]
_I2 = types.int64[:, ::1]
_A4 = types.float64[:, :, :, ::1]  # per substep, the stage inertias of a tracking tick
_R2 = types.Array(types.float64, 2, "C", readonly=True)  # a rigid dough's frozen M_o
_RA1 = types.Array(types.float64, 1, "C", readonly=True)  # a ToolState's frozen vectors

_CATCH = "tosscatch.planning.catch._kernels"
_CHAIN = (_A3, _A2, types.boolean[::1], _A1, _A2, _A3, _A2, _i8, _A1)  # Chain.arrays()


@dataclasses.dataclass(frozen=True)
class Kernel:
    """A numba kernel and the argument types its callers pass."""

    module: str
    name: str
    args: tuple[types.Type, ...]

    @property
    def label(self) -> str:
        return f"{self.module.removeprefix('tosscatch.')}.{self.name}"

    def dispatcher(self) -> Any:
        return getattr(importlib.import_module(self.module), self.name)


#: The kernels of a default pizza run by group: kernels of a group share the numba functions
#: they call, so a group is compiled in one process. Their compile times (the idle 2-core
#: machine, empty cache, one process in this order, seconds): grasp 27.3 (the serial chain's
#: terms 12.7 and the grasp step 11.4 of it), control 13 (the tracking loop with its tick),
#: checks 12.2 (the IK descent and the pose check 4.1 and 4.4), rotation_shoot 11.6 (the
#: Newton iteration 8.0), friction 7.9, toss_plan 5.6, translation 3.5, flight 2.8: 87 s in
#: all; a group compiles the chain's functions it calls into its own kernels, so a group
#: alone costs more (toss_plan about 16 s of CPU on a loaded machine).
GROUPS: dict[str, tuple[Kernel, ...]] = {
    "rotation_shoot": (  # the rotation's guess, Newton iteration and warm start's shift
        Kernel(f"{_CATCH}.rotation", "linear_guess", (
            _A1, _A1, _A1, _A1, _A1, _f8, _f8, _f8, _f8, _f8,
        )),
        Kernel(f"{_CATCH}.rotation", "newton_rotation", (
            _A1, _A1, _A1, _A1, _A1, _A1, _A1, _f8, _f8, _i8, _b1, _b1, _f8, _f8, _f8, _f8,
            _i8, _i8, _i8, _I2, _A1, _I2, _A1, _i8,
        )),
        Kernel(f"{_CATCH}.rotation", "shift_unknowns", (
            _A2, _f8, _A1, _A1, _f8, _f8, _A1, _A1, _A1, _A1, _A1, _f8, _f8, _f8, _f8, _f8,
        )),
        Kernel(f"{_CATCH}.rotation", "fill_cost_row", (_A3, _A1, _f8, _f8, _i8, _i8, _i8)),
    ),
    "grasp": (
        Kernel("tosscatch.grasp._kernels", "system_terms", (
            _A2, _R2, _A2, _f8, _A2, _A2, _A1, _A2, _A2, _A2, _A2, _A1, _A1,
        )),
        Kernel("tosscatch.grasp._kernels", "kkt_solve", (_A2, _A2, _A1, _A1, _A1)),
        # the arm's chain (robots.chain: _CHAIN its arrays) and the grasp DAE's compiled step
        Kernel("tosscatch.robots.chain", "dynamics_terms_unchecked", (*_CHAIN, _A1, _A1)),
        Kernel("tosscatch.grasp._kernels", "rkmk4_step", (
            *_CHAIN, _A2, _A3, _A3, _f8, _A2, _A2, _A2, _A1, _A1, _A1,
            _A2, _A2, _A2, _A2, _A2, _A1, _A1, _f8,
        )),
        # the tool's manipulability index at every sample of a trajectory (the catch's report)
        Kernel("tosscatch.robots.manipulability", "manipulability_along", (*_CHAIN, _A2, _A1)),
        # the run folder's arm polyline and tool twists at every sample (its serialiser)
        Kernel("tosscatch.scenarios.pizza.arm_samples", "arm_samples", (
            _A3, _A2, types.boolean[::1], _A2, _i8, _A2, _A2, _A3, _A2,
        )),
    ),
    "control": (
        Kernel("tosscatch.control._kernels", "toss_torques", (
            _A2, _R2, _A1, _A1, _A1, _A1, _A2, _A1, _A2, _A1, _A2, _A1,
        )),
        # the tracking loops' runs of ticks with their log (each tick the toss law, the grasp's
        # look-ahead and RKMK4 steps: control._kernels.tracking_tick, which a run calls only
        # from here; the dough's inertias per tick)
        Kernel("tosscatch.control._kernels", "track_ticks", (
            *_CHAIN, _A2, _A2, _A4, _A4, types.float64[:, :, :, :, ::1],
            types.float64[:, :, :, :, ::1], _f8, _A2, _A2, _A2, _A1, _A1, _A1, _A1, _A2, _A2,
            _f8, _f8, _f8, _i8, _b1, _A2, _A2, _A2, _A3, _A3, _A2, _A2, _A1,
        )),
    ),
    # the toss plan's resolved rates and Magnus rotation (tosscatch.planning.toss._kernels,
    # 1.7 CPU s, compiled in the process that tosses: a run calls them first)
    "toss_plan": (
        Kernel("tosscatch.planning.toss._kernels", "rk4_stage", (
            _A2, _A2, _A2, _A2, _A1, _A2, _i8, _b1, _A1, _f8, _A1, _A1,
        )),
        Kernel("tosscatch.planning.toss._kernels", "rk4_combine", (_A1, _f8, _A1, _A1, _A1, _A1)),
        Kernel("tosscatch.planning.toss._kernels", "magnus_rotation", (_A2, _A1, _f8, _f8, _i8)),
        # the resolved rates' whole RK4 and the samples' qddot and torques on the arm's chain
        Kernel("tosscatch.planning.toss._kernels", "integrate_rates", (
            *_CHAIN, _A2, _A2, _A1, _A2, _b1, _A1, _A1, _A2, _A2, _A3, _A3,
        )),
        Kernel("tosscatch.planning.toss._kernels", "motion_torques", (
            *_CHAIN, _A1, _A2, _A2, _A2, _A2, _A2, _A2,
        )),
        # the least singular value's sample over a plan's motions (JointMotion.least_sigma)
        Kernel("tosscatch.planning.toss._kernels", "least_singular_sample", (_A3, _i8)),
    ),
    # the friction requirement's compiled scan at fixed normals (grasp._friction_kernels; the
    # toss planner calls it first)
    "friction": (
        Kernel("tosscatch.grasp._friction_kernels", "fixed_normal_scan", (
            _A2, _i8, _f8, _i8, _A1, _A1, _A2, _A2, _A2, _A2, _f8, _f8, _f8,
        )),
    ),
    # the true dough's flight (bodies.flight: RKMK4 with the air's wrench, a whole block)
    "flight": (
        Kernel("tosscatch.bodies.flight", "rkmk4_flight", (
            _A4, _A4, _A2, _A1, _b1, _A1, _f8, _f8, _f8, _A3, _A2,
        )),
    ),
    "translation": (  # the free final time in one call, the solution at a fixed one
        Kernel(f"{_CATCH}.translation", "target_axes", (_RA1, _RA1, _RA1, _A1)),
        Kernel(f"{_CATCH}.translation", "translation_solution", (
            _f8, _f8, _f8, _f8, _A2, _f8, _f8, _b1,
        )),
        Kernel(f"{_CATCH}.translation", "free_translation", (
            _A2, _A2, _i8, _f8, _f8, _f8, _f8, _f8, _b1,
        )),
        # a warm replan's local refinement of t_f
        Kernel(f"{_CATCH}.translation", "warm_translation", (*(_f8,) * 6, _A2, _f8, _f8, _b1)),
        # the workspace ball's window (a config with catch.workspace, e.g. the paper preset)
        Kernel(f"{_CATCH}.translation", "reach_intervals", (
            _A2, _f8, _f8, _f8, _f8, _A1, _f8, _i8,
        )),
        # the catch target of a flight and the free final time from it in one call
        Kernel(f"{_CATCH}.translation", "catch_target", (
            _RA1, _RA1, _R2, _RA1, _f8, _f8, _f8, _f8,
        )),
        Kernel(f"{_CATCH}.translation", "solve_free", (
            types.Tuple((*(types.UniTuple(_f8, 3),) * 2, _f8, *(types.UniTuple(_f8, 3),) * 3, _f8)),
            _RA1, _RA1, _RA1, _A2, _f8, _f8, _f8, _i8, _f8, _f8, _f8, _f8, _b1, _A2,
        )),
    ),
    "checks": (  # the residual checks, one call each for the translation and the rotation
        Kernel(f"{_CATCH}.checks", "translation_residuals", (
            _A2, _f8, _f8, _i8, _f8, _f8, _i8, _A1,
        )),
        Kernel(f"{_CATCH}.checks", "rotation_residuals", (
            _A3, _A1, _A1, _A1, _f8, _f8, _f8, _A1, _b1,
        )),
        # the catch window's inverse kinematics: one descent on the arm's chain
        Kernel("tosscatch.robots.ik", "_dls_chain", (
            *_CHAIN, _A1, _A1, _A2, _A1, _f8, _f8, _i8, _f8, _f8, _i8,
        )),
        # the catch window's whole pose check (its descents, sigma_min, the weighted velocity)
        Kernel("tosscatch.robots.joint_reach", "_reach_chain", (
            *_CHAIN, _A1, _A1, _A2, _A1, _A1, _A1, _A1, _A1, _A1, _i8,
        )),
    ),
}  # fmt: skip

#: The groups of the catch planner (compiled by :class:`BackgroundCompile` during the toss).
PLANNER_GROUPS = ("translation", "rotation_shoot", "checks")

#: Relative compile cost of each group (the CPU seconds above), for sharing out the work.
_COST = {
    "grasp": 27.3, "control": 13.0, "checks": 12.2, "rotation_shoot": 11.6, "friction": 7.9,
    "toss_plan": 5.6, "translation": 3.5, "flight": 2.8,
}  # fmt: skip


@dataclasses.dataclass(frozen=True)
class KernelReport:
    """One kernel brought into a process: ``compiled`` numba compilations it took (0: loaded
    from the cache), in ``seconds`` [s]; ``cache_path`` the folder of its cache files."""

    label: str
    compiled: int
    seconds: float
    cache_path: str


class _Count(event.Listener):
    def __init__(self) -> None:
        self.n = 0

    def on_start(self, ev: event.Event) -> None:
        pass

    def on_end(self, ev: event.Event) -> None:
        self.n += 1  # one per function and signature, nested ones included


def compile_group(group: str) -> Iterator[KernelReport]:
    """Compile (or load from the cache) the kernels of ``group`` in this process."""
    for kernel in GROUPS[group]:
        dispatcher = kernel.dispatcher()
        count = _Count()
        t0 = time.perf_counter()
        with event.install_listener("numba:compile", count):
            dispatcher.compile(kernel.args)
        seconds = time.perf_counter() - t0
        yield KernelReport(kernel.label, count.n, seconds, str(dispatcher.stats.cache_path))


def is_cached(kernel: Kernel) -> bool:
    """Whether numba's cache holds ``kernel`` for its signature (numba's cache index)."""
    dispatcher = kernel.dispatcher()
    try:
        cache = dispatcher._cache
        key = cache._index_key(kernel.args, dispatcher.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except (AttributeError, OSError):  # another numba, or no index: assume it is missing
        return False


def share_out(groups: Sequence[str], workers: int) -> list[list[str]]:
    """``groups`` shared among ``workers`` processes, longest first to the least loaded."""
    loads: list[tuple[float, list[str]]] = [(0.0, []) for _ in range(max(1, workers))]
    for group in sorted(groups, key=lambda g: -_COST[g]):
        i = min(range(len(loads)), key=lambda j: loads[j][0])
        loads[i] = (loads[i][0] + _COST[group], [*loads[i][1], group])
    return [names for _, names in loads if names]


class _Child:
    """A child process compiling ``groups`` into the cache (one JSON line per kernel on
    ``stdout``), in its own session; its stderr goes to a temporary file, read on failure."""

    def __init__(self, groups: Sequence[str], stdout: int, pass_fds: Sequence[int] = ()) -> None:
        self.groups = tuple(groups)
        self._err = tempfile.TemporaryFile()  # noqa: SIM115 (read by failure(), freed with self)
        self.proc = subprocess.Popen(
            _child_argv(groups), stdin=subprocess.DEVNULL,
            stdout=stdout, stderr=self._err, text=True, start_new_session=True, pass_fds=pass_fds,
        )  # fmt: skip

    def failure(self) -> str | None:
        """``None`` after a clean exit, else the groups, exit code and last stderr line."""
        if self.proc.returncode == 0:
            return None
        self._err.seek(0)
        last = (self._err.read().decode(errors="replace").strip().splitlines() or [""])[-1]
        return f"{' '.join(self.groups)}: exit {self.proc.returncode} {last}".rstrip()


def _child_argv(groups: Sequence[str]) -> list[str]:
    """The command of a child compiling ``groups``."""
    return [sys.executable, "-m", "tosscatch._warmup", *groups]


def _stop(children: Sequence[_Child]) -> None:
    """Terminate the children still running and wait for all of them."""
    for child in children:
        if child.proc.poll() is None:
            child.proc.terminate()
    for child in children:
        child.proc.wait()


@dataclasses.dataclass(frozen=True)
class WarmupReport:
    """What :func:`warm_up` did: every kernel's report, the wall time [s], the workers."""

    kernels: tuple[KernelReport, ...]
    seconds: float
    workers: int
    failures: tuple[str, ...]

    @property
    def cache_paths(self) -> tuple[str, ...]:
        return tuple(sorted({k.cache_path for k in self.kernels}))


def warm_up(workers: int, progress: Callable[[KernelReport], None] | None = None) -> WarmupReport:
    """Compile every kernel of :data:`GROUPS` into numba's cache in ``workers`` child
    processes; ``progress`` is called as each kernel is done. A kernel already cached is
    only loaded. Interrupted, the children are stopped before the interrupt propagates."""
    t0 = time.perf_counter()
    shares = share_out(list(GROUPS), workers)
    lines: queue.Queue[str | None] = queue.Queue()
    children = [_Child(share, subprocess.PIPE) for share in shares]
    readers = [threading.Thread(target=_read, args=(c, lines), daemon=True) for c in children]
    for reader in readers:
        reader.start()
    done: list[KernelReport] = []
    try:
        finished = 0
        while finished < len(children):
            try:
                line = lines.get(timeout=0.2)  # a timeout, so that signals are handled
            except queue.Empty:
                continue
            if line is None:
                finished += 1
                continue
            done.append(KernelReport(**json.loads(line)))
            if progress is not None:
                progress(done[-1])
    finally:
        _stop(children)
    failures = tuple(f for f in (c.failure() for c in children) if f is not None)
    return WarmupReport(tuple(done), time.perf_counter() - t0, len(children), failures)


def _read(child: _Child, lines: queue.Queue[str | None]) -> None:
    assert child.proc.stdout is not None
    for line in child.proc.stdout:
        lines.put(line)
    lines.put(None)


class BackgroundCompile:
    """The catch planner's kernels compiled by a child process while this one works.

    ``with BackgroundCompile(): run()`` starts the child for the planner kernels the cache
    lacks (none: no child); the first of them this process calls waits for the child and
    then loads them all from the cache.

    ``interpreted``: while the child compiles, a call of one of its kernels that numba has
    not compiled in this process runs the kernel's interpreted twin
    (:func:`tosscatch._interpreted.twin`, the same code as plain Python) instead of waiting;
    the first such call after the child ended loads the compiled kernels from the cache (a
    failed child: this process compiles them, with a logged warning). The switch is on each
    dispatcher's miss path (``_compile_for_args``, which numba's C dispatcher looks up on
    the dispatcher for argument types it has no compiled code for), so call sites and a
    kernel already compiled are untouched.

    ``detach``: leaving the block normally leaves a child still running, to finish the cache
    for the next process (it runs in its own session with no terminal; numba's atomic writes
    keep the cache usable wherever it stops); otherwise, and on an exception, leaving the
    block stops it. One child at a time compiles a cache's groups: the child holds a lock
    file, and a process that finds it held starts none and waits for that child's end (or,
    interpreted, runs the twins until then).
    """

    def __init__(
        self,
        groups: Sequence[str] = PLANNER_GROUPS,
        *,
        interpreted: bool = False,
        detach: bool = False,
    ) -> None:
        self.groups = [g for g in groups if not all(is_cached(k) for k in GROUPS[g])]
        self.interpreted, self.detach = interpreted, detach
        self._child: _Child | None = None
        self._lock = _lock_path(self.groups) if self.groups else ""
        self._others = False  # another process's child compiles the groups
        self._hooked: list[tuple[Any, Any]] = []  # dispatchers and their own caches
        self._misses: list[Any] = []  # dispatchers whose misses run twins
        self.waited_s = 0.0
        #: calls answered by an interpreted twin
        self.interpreted_calls = 0

    def __enter__(self) -> BackgroundCompile:
        if not self.groups:
            return self
        start, lock_fd = _claim(self._lock)
        if start:
            fds = () if lock_fd is None else (lock_fd,)  # the child holds the lock till it ends
            self._child = _Child(self.groups, subprocess.DEVNULL, pass_fds=fds)
            if lock_fd is not None:
                os.close(lock_fd)
        self._others = not start
        for group in self.groups:
            for kernel in GROUPS[group]:
                dispatcher = kernel.dispatcher()
                self._hooked.append((dispatcher, dispatcher._cache))
                dispatcher._cache = _AfterChild(dispatcher._cache, self)
        if self.interpreted:
            self._misses = _module_dispatchers(self.groups)
            for dispatcher in self._misses:
                dispatcher._compile_for_args = _Twin(dispatcher, self)
        return self

    def compiling(self) -> bool:
        """Whether the child (this process's, or another's that holds the lock) still runs."""
        if self._child is not None:
            return self._child.proc.poll() is None
        return self._others and _held(self._lock)

    def wait(self) -> None:
        """Wait for the child (if any) and restore the dispatchers."""
        t0 = time.perf_counter()
        if self._child is not None:
            self._child.proc.wait()
            failure = self._child.failure()
            if failure is not None and (self._hooked or self._misses):  # compiled here
                _log.warning("background compile failed (%s)", failure)
        elif self._others:
            _wait_for(self._lock)
        self.waited_s += time.perf_counter() - t0
        if self._hooked or self._misses:
            _log.info("background compile ended; %d calls ran interpreted", self.interpreted_calls)
        self._unhook()

    def _unhook(self) -> None:
        for dispatcher, cache in self._hooked:
            dispatcher._cache = cache
        for dispatcher in self._misses:
            dispatcher.__dict__.pop("_compile_for_args", None)
        self._hooked, self._misses = [], []

    def __exit__(
        self,
        kind: type[BaseException] | None,
        err: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._child is not None and (err is not None or not self.detach):
            _stop([self._child])
        self._unhook()


class _AfterChild:
    """A dispatcher's numba cache whose loads wait for the background child first."""

    def __init__(self, cache: Any, background: BackgroundCompile) -> None:
        self._cache, self._background = cache, background

    def load_overload(self, sig: Any, target_context: Any) -> Any:
        self._background.wait()
        return self._cache.load_overload(sig, target_context)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._cache, name)


class _Twin:
    """A dispatcher's miss path: the kernel's interpreted twin while the child compiles
    (numba's C dispatcher calls what ``_compile_for_args`` returns), numba's own after."""

    def __init__(self, dispatcher: Any, background: BackgroundCompile) -> None:
        from tosscatch._interpreted import twin

        self._dispatcher, self._background = dispatcher, background
        self._twin = twin(dispatcher)

    def __call__(self, *args: Any, **kws: Any) -> Any:
        if self._background.compiling():
            self._background.interpreted_calls += 1
            return self._twin
        self._background.wait()  # restores numba's own _compile_for_args
        return self._dispatcher._compile_for_args(*args, **kws)


def _module_dispatchers(groups: Sequence[str]) -> list[Any]:
    """The numba dispatchers defined in the modules of ``groups``' kernels: the kernels and
    those that Python calls directly but no group lists (their misses run twins too)."""
    from numba.core.dispatcher import Dispatcher

    names = dict.fromkeys(k.module for g in groups for k in GROUPS[g])
    return [
        value
        for name in names
        for value in vars(importlib.import_module(name)).values()
        if isinstance(value, Dispatcher) and value.py_func.__module__ == name
    ]


def _lock_path(groups: Sequence[str]) -> str:
    """The lock file of ``groups`` in the cache their first kernel uses."""
    cache = GROUPS[groups[0]][0].dispatcher().stats.cache_path
    key = hashlib.sha256(f"{cache}\0{' '.join(sorted(groups))}".encode()).hexdigest()[:16]
    return os.path.join(tempfile.gettempdir(), f"tosscatch-compile-{key}.lock")


def _claim(path: str) -> tuple[bool, int | None]:
    """Whether to start a child, and the descriptor holding the lock for it (``None``: no
    locking where ``fcntl`` is missing or the file cannot be opened)."""
    if fcntl is None:
        return True, None
    try:
        fd = os.open(path, os.O_RDONLY | os.O_CREAT, 0o644)
    except OSError:
        return True, None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:  # held by another process's child
        os.close(fd)
        return False, None
    return True, fd


def _held(path: str) -> bool:
    """Whether a child holds the lock file ``path``."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        return False
    except OSError:
        return True
    finally:
        os.close(fd)


def _wait_for(path: str) -> None:
    """Wait until no child holds the lock file ``path``."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_SH)
    finally:
        os.close(fd)


def main(groups: Sequence[str]) -> int:
    """The child: compile ``groups``, one JSON line per kernel on stdout."""
    for group in groups:
        for report in compile_group(group):
            print(json.dumps(dataclasses.asdict(report)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
