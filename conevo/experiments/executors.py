"""Where the runs of a study execute: this process, a pool of processes, or a Ray cluster.

An executor's ``run(fn, items, shared)`` calls ``fn(item, shared)`` for every item and yields
the results as they finish. Results never depend on the executor: every run's randomness
comes from its own seed, and the engine's result does not depend on its thread count.

A worker process never outlives the study that started it: killed with ``kill -9``, the study
takes its workers with it (on Linux the kernel kills them at once; elsewhere, and as a second
guard, each worker checks every :data:`WATCH_S` seconds that its parent is still there), so no
orphan goes on writing runs beside a resumed study. Runs are crash-safe, so a worker stopped
at any point loses only the generations since its run's last checkpoint.

On Ray, each task binds its worker to die with the worker's parent, its node's raylet (the
kernel's parent-death signal, as above): a task never outlives its node. On a local instance
(``--ray local``) Ray ends the raylet with the study's process, so a study killed with
``kill -9`` takes its running tasks with it at once, and the reaper
(:mod:`conevo.experiments.reaper`) ends Ray's other processes; on a cluster, Ray ends a dead
driver's tasks itself (docs/scaling.md measures it), and a run's lock keeps a resumed study
from writing the same run folder meanwhile.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from typing import Any

from conevo.validation import InputError

#: Seconds between a worker's checks that the process that started it is alive.
WATCH_S = 0.5
_PR_SET_PDEATHSIG = 1  # prctl(2)


def cores() -> int:
    """CPU cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


class SerialExecutor:
    """Runs one after another in this process (the engine still uses every core)."""

    name = "serial"

    def run(self, fn: Callable, items: list, shared: Any) -> Iterator[Any]:
        for item in items:
            yield fn(item, shared)


def _limit_threads(threads: int) -> None:
    import numba

    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))


def _end_with_parent(parent: int) -> None:
    """Make this process die when ``parent`` does (see the module docstring)."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(WATCH_S)
        os._exit(1)

    if os.getppid() != parent:  # the parent died before the kernel was told
        os._exit(1)
    threading.Thread(target=watch, name="conevo-parent-watch", daemon=True).start()


def _start_worker(threads: int, parent: int) -> None:
    _end_with_parent(parent)
    _limit_threads(threads)


#: Whether this process (a Ray worker) is bound to die with its raylet already.
_bound = False


def _one_thread_task(fn: Callable, item: Any, shared: Any) -> Any:
    """``fn(item, shared)`` in a Ray worker: the engine on one thread (Ray gives each task one
    CPU), and the worker bound to die with its raylet (the module docstring)."""
    global _bound
    if not _bound:
        _end_with_parent(os.getppid())
        _bound = True
    _limit_threads(1)
    return fn(item, shared)


class ProcessExecutor:
    """``workers`` processes, each running whole runs; the cores are shared between them."""

    name = "processes"

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise InputError(f"--workers must be >= 1, got {workers}")
        self.workers = workers
        self.threads = max(1, cores() // workers)

    def run(self, fn: Callable, items: list, shared: Any) -> Iterator[Any]:
        if not items:
            return
        # workers are started by the thread that submits (this one), which the kernel's
        # parent-death signal watches
        pool = ProcessPoolExecutor(self.workers, mp_context=get_context("spawn"),
                                   initializer=_start_worker,
                                   initargs=(self.threads, os.getpid()))
        done = False
        try:
            futures = [pool.submit(fn, item, shared) for item in items]
            for future in as_completed(futures):
                yield future.result()
            done = True
        except BrokenProcessPool:
            raise InputError("a worker process died (killed, or out of memory); the finished "
                             "runs are kept: run again with --resume") from None
        finally:
            # after a failure, report it at once: runs still in progress go on in their
            # workers, which end when this process ends
            pool.shutdown(wait=done, cancel_futures=True)


class RayExecutor:
    """Runs as Ray tasks on a local Ray instance (``"local"``) or a cluster address.

    A task that fails (a worker dies, a node is lost) is retried up to ``retries`` times; the
    retried run resumes from its newest checkpoint. On a cluster, the study folder must be
    on a file system every node sees.
    """

    name = "ray"

    def __init__(self, address: str = "local", retries: int = 3) -> None:
        try:
            import ray
        except ImportError:
            raise InputError("--ray needs Ray: pip install 'conevo[ray]'") from None
        self.ray = ray
        self.address = address
        self.retries = retries

    def run(self, fn: Callable, items: list, shared: Any) -> Iterator[Any]:
        ray = self.ray
        if not items:
            return
        if not ray.is_initialized():
            if self.address == "local":
                reaper = _start_reaper()
                # "local": a new instance of its own, never one a `ray start` left running
                ray.init(address="local", num_cpus=cores(), include_dashboard=False,
                         log_to_driver=False)
                reaper.stdin.write(b"\n")  # record Ray's processes now: answered when done
                reaper.stdin.flush()
                reaper.stdout.readline()
            else:
                ray.init(address=self.address, log_to_driver=False)
        remote = ray.remote(num_cpus=1, max_retries=self.retries,
                            retry_exceptions=True)(_one_thread_task)
        shared_ref = ray.put(shared)
        pending = [remote.remote(fn, item, shared_ref) for item in items]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield self._result(done[0])

    def _result(self, ref: Any) -> Any:
        """A finished task's result; a run's own error (a damaged file, a folder in use) as it
        was raised, and a worker or node lost more often than retried as one line."""
        exceptions = self.ray.exceptions
        try:
            return self.ray.get(ref)
        except exceptions.RayTaskError as exc:
            if isinstance(exc.cause, (InputError, OSError)):
                raise exc.cause from None
            raise
        except exceptions.RayError as exc:
            raise InputError(f"a run was lost on Ray {self.retries + 1} times "
                             f"({type(exc).__name__}: its worker or node died); the finished "
                             "runs are kept: run again with --resume") from None


#: The reaper of this process's local Ray instance (kept: its pipe must stay open).
_REAPERS: list[subprocess.Popen] = []


def _start_reaper() -> subprocess.Popen:
    """Start the reaper of :mod:`conevo.experiments.reaper` for this process."""
    reaper = subprocess.Popen([sys.executable, "-m", "conevo.experiments.reaper",
                               str(os.getpid())], stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    _REAPERS.append(reaper)
    return reaper


def make_executor(workers: int | None = None, ray: str | None = None):
    """The executor for the CLI's ``--workers K`` / ``--ray local|ADDRESS`` (default: serial)."""
    if workers is not None and ray is not None:
        raise InputError("choose either --workers or --ray, not both")
    if ray is not None:
        return RayExecutor(ray)
    if workers is not None and workers != 1:
        return ProcessExecutor(workers)
    return SerialExecutor()
