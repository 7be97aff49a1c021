"""Executors: where the candidates of a generation are evaluated.

All three take ``map_chunks(fn, shared, chunks)`` -> ``[fn(shared, chunk) for chunk in chunks]``
in input order, so the GA (which draws every random number in the main process and only
sends deterministic work out) gives bit-identical results on any of them; and
``map_as_completed(fn, shared, items)``, which yields each item's result as soon as it is
done (the sweep keeps the finished scenarios when it is interrupted):

* :class:`SerialExecutor` - in this process.
* :class:`ProcessExecutor` - local worker processes (``workers=None``: all cores), with the
  BLAS/OpenMP thread variables set to 1 (``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS``,
  ``MKL_NUM_THREADS``, ...) and the BLAS pools limited to one thread, so N workers use N
  cores and do not oversubscribe them. Where the platform has it (Linux, macOS) the workers
  are forked from Python's fork server, which imports :data:`PRELOAD` once (about 0.5 s of
  NumPy, SciPy and ridelab) for every pool of the process; elsewhere each worker is a new
  interpreter (``spawn``) that imports them itself. Either way a worker starts from a fresh
  interpreter's state, never from a copy of the caller's. Workers end with the process that
  made the pool, even when it is killed by SIGKILL (:func:`_die_with_parent`).
* :class:`DaskExecutor` - a Dask distributed cluster: ``scheduler="tcp://HOST:PORT"`` for an
  existing one, or an in-process ``LocalCluster`` (``n_workers``, one thread each; Dask's
  nanny sets the same thread variables to 1 by default). Dask is an optional extra
  (``pip install "ridelab[dask]"``); without it a :class:`MissingDependencyError` says so.

Use as context managers (``with ProcessExecutor(2) as ex: ...``) so workers are shut down.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

from ..errors import ParameterError, RidelabError

#: Environment variables pinned to 1 in worker processes.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                    "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")
#: Modules the fork server imports before it forks the first worker: what the GA's and the
#: sweep's work needs (NumPy, SciPy, the models, designers and analysis).
PRELOAD = ("ridelab.tuning",)


def start_method() -> str:
    """How :class:`ProcessExecutor` starts its workers: ``"forkserver"`` where the platform
    has it, else ``"spawn"``."""
    return "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"


class MissingDependencyError(RidelabError, ImportError):
    """An optional dependency (e.g. Dask) is needed for the requested feature."""


def split_chunks(items: Sequence[Any], n_chunks: int) -> list[list[Any]]:
    """Split ``items`` into at most ``n_chunks`` contiguous, nearly equal, non-empty lists."""
    items = list(items)
    n = max(1, min(int(n_chunks), len(items)))
    q, r = divmod(len(items), n)
    out, start = [], 0
    for k in range(n):
        stop = start + q + (1 if k < r else 0)
        out.append(items[start:stop])
        start = stop
    return [c for c in out if c]


class Executor:
    """Interface of the executors: ``map_chunks``, ``map``, ``map_as_completed``,
    ``describe``; subclass it for another backend.

    A subclass sets ``n_workers`` (for chunking) and ``kind`` and implements
    :meth:`map_chunks`; :meth:`map_as_completed` runs the items one after another through
    it unless the subclass yields them as its workers finish them. ``describe()`` is
    JSON-ready."""

    n_workers: int = 1
    kind: str = "executor"

    def map_chunks(self, fn: Callable, shared: Any, chunks: Sequence[Any]) -> list[Any]:
        raise NotImplementedError  # pragma: no cover

    def map(self, fn: Callable, shared: Any, items: Sequence[Any]) -> list[Any]:
        """fn(shared, chunk) -> list per chunk; items split into ~2 chunks per worker and
        the results flattened back in input order."""
        chunks = split_chunks(items, 2 * self.n_workers if self.n_workers > 1 else 1)
        out: list[Any] = []
        for res in self.map_chunks(fn, shared, chunks):
            out.extend(res)
        return out

    def map_as_completed(self, fn: Callable, shared: Any,
                         items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """(i, fn(shared, [items[i]])[0]) for every item, each as soon as it is done (in no
        set order where the work runs in parallel), so that a caller interrupted part way
        keeps what was finished. Closing the iterator early (or an interrupt while it
        waits) cancels the items not yet started. Here: one item after another."""
        for i, item in enumerate(items):
            yield i, self.map_chunks(fn, shared, [[item]])[0][0]

    def describe(self) -> dict[str, Any]:
        return {"kind": self.kind, "n_workers": self.n_workers}

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class SerialExecutor(Executor):
    """Everything in this process."""

    kind = "serial"

    def map_chunks(self, fn, shared, chunks):
        return [fn(shared, c) for c in chunks]


def _check_workers(workers, owner: str) -> int:
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(owner, "workers", "None (all cores) or an integer >= 1", workers)
    return workers


def worker_environment() -> dict[str, str | None]:
    """The thread variables as a worker sees them (used by the tests)."""
    return {k: os.environ.get(k) for k in THREAD_VARIABLES}


def worker_blas_threads() -> dict[str, int]:
    """The thread count of each BLAS/OpenMP pool this process has loaded, by library file
    (threadpoolctl): a worker of :class:`ProcessExecutor` reports 1 for each."""
    from threadpoolctl import threadpool_info
    return {Path(info["filepath"]).name: info["num_threads"] for info in threadpool_info()}


def _noop(_shared, chunk):
    return [os.getpid() for _ in chunk]


#: Seconds between a worker's checks that its parent still exists.
PARENT_POLL_S = 0.5


def _parent_gone(parent_pid: int, started_by: int) -> bool:
    """The process that made the pool (``parent_pid``) has ended, or the worker's own parent
    (``started_by``: that process under spawn, the fork server under forkserver) has, and the
    worker was re-parented."""
    if os.getppid() != started_by:
        return True
    try:
        os.kill(parent_pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:             # exists, owned by another user (a reused pid)
        return False
    return False


def _die_with_parent(parent_pid: int) -> None:
    """Worker initialiser: the BLAS pools are limited to one thread (a fork server started
    by other code may not have the thread variables), and the worker ends when the process
    that made the pool ends, however it ended (SIGKILL included, which runs no cleanup in
    it). On Linux the kernel sends the worker SIGKILL at its parent's death (prctl
    PR_SET_PDEATHSIG); the fork server, its parent under forkserver, ends when the process
    that started it does. Everywhere a daemon thread checks every PARENT_POLL_S that the
    pool's process still exists and the worker has not been re-parented
    (:func:`_parent_gone`), and exits the worker otherwise."""
    import signal
    import sys
    import threading
    import time

    from threadpoolctl import threadpool_limits

    for k in THREAD_VARIABLES:
        os.environ[k] = "1"
    threadpool_limits(1)
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    started_by = os.getppid()
    if _parent_gone(parent_pid, started_by):    # it died before the call above
        os._exit(1)

    def watch():
        while True:
            time.sleep(PARENT_POLL_S)
            if _parent_gone(parent_pid, started_by):
                os._exit(1)

    threading.Thread(target=watch, name="ridelab-parent-watch", daemon=True).start()


class ProcessExecutor(Executor):
    """Local worker processes (fork server or spawn), one BLAS thread each.

    The workers are forked from Python's fork server where the platform has one, else
    spawned (:func:`start_method`; module docstring)."""

    kind = "processes"

    def __init__(self, workers: int | None = None):
        self.n_workers = _check_workers(workers, "ProcessExecutor")
        context = mp.get_context(start_method())
        if context.get_start_method() == "forkserver":
            # takes effect when the server starts (once per process; a running one keeps
            # what it has imported)
            context.set_forkserver_preload(list(PRELOAD))
        saved = {k: os.environ.get(k) for k in THREAD_VARIABLES}
        try:
            for k in THREAD_VARIABLES:
                os.environ[k] = "1"
            self._pool = ProcessPoolExecutor(max_workers=self.n_workers, mp_context=context,
                                             initializer=_die_with_parent,
                                             initargs=(os.getpid(),))
            # start every worker now, while the variables are set (spawn copies os.environ;
            # a fork server started now is started with them, before it imports NumPy)
            list(self._pool.map(_noop, [None] * self.n_workers, [[0]] * self.n_workers))
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v

    def map_chunks(self, fn, shared, chunks):
        futures = [self._pool.submit(fn, shared, c) for c in chunks]
        return [f.result() for f in futures]

    def map_as_completed(self, fn, shared, items):
        from concurrent.futures import as_completed
        futures = {self._pool.submit(fn, shared, [item]): i for i, item in enumerate(items)}
        try:
            for f in as_completed(futures):
                yield futures[f], f.result()[0]
        finally:
            for f in futures:
                f.cancel()

    def close(self):
        self._pool.shutdown(wait=True, cancel_futures=True)


def _import_distributed():
    try:
        from distributed import Client, LocalCluster
    except ImportError as err:
        raise MissingDependencyError(
            "Dask is not installed, so --scheduler / the Dask executor cannot run. Install the "
            "optional extra: pip install \"ridelab[dask]\" (or pip install \"dask[distributed]\")"
            f" [{err}]") from None
    return Client, LocalCluster


class DaskExecutor(Executor):
    """A Dask distributed cluster: ``scheduler`` address, or a new LocalCluster.

    ``processes``: LocalCluster workers as processes (True) or threads (False).
    The shared data is scattered (broadcast) once per shared object and reused.
    """

    kind = "dask"

    def __init__(self, scheduler: str | None = None, n_workers: int | None = None,
                 processes: bool = True):
        Client, LocalCluster = _import_distributed()
        self.scheduler = scheduler
        self._cluster = None
        self._shared = None
        if scheduler is None:
            n = _check_workers(n_workers, "DaskExecutor")
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1,
                                         processes=processes, dashboard_address=None)
            self._client = Client(self._cluster)
        else:
            if not isinstance(scheduler, str) or "://" not in scheduler:
                raise ParameterError("DaskExecutor", "scheduler", "an address like "
                                     "tcp://HOST:PORT", scheduler)
            try:
                self._client = Client(scheduler, timeout="10s")
            except OSError as err:
                raise RidelabError(f"cannot connect to the Dask scheduler at {scheduler}: "
                                   f"{err}") from None
        self.n_workers = max(1, len(self._client.scheduler_info().get("workers", {})))

    def _scattered(self, shared):
        """``shared`` on every worker, scattered once per shared object (hash=False: a fresh
        key, so releasing an earlier future never cancels these tasks)."""
        if self._shared is None or self._shared[0] is not shared:
            self._shared = (shared, self._client.scatter(shared, broadcast=True, hash=False))
        return self._shared[1]

    def map_chunks(self, fn, shared, chunks):
        data = self._scattered(shared)
        futures = [self._client.submit(fn, data, c, pure=False) for c in chunks]
        return self._client.gather(futures)

    def map_as_completed(self, fn, shared, items):
        from distributed import as_completed
        data = self._scattered(shared)
        futures = {self._client.submit(fn, data, [item], pure=False): i
                   for i, item in enumerate(items)}
        try:
            for f in as_completed(futures):
                yield futures[f], f.result()[0]
        finally:
            self._client.cancel(list(futures))

    def describe(self):
        return {"kind": self.kind, "n_workers": self.n_workers,
                "scheduler": self.scheduler or "local_cluster"}

    def close(self):
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_executor(workers: int | None = 1, scheduler: str | None = None) -> Executor:
    """``scheduler`` given: Dask; else ``workers == 1``: serial; else local processes
    (``workers=None``: all cores). ``scheduler="local"`` starts a Dask LocalCluster with
    ``workers`` processes."""
    if scheduler is not None:
        if scheduler == "local":
            return DaskExecutor(None, n_workers=workers)
        return DaskExecutor(scheduler)
    n = _check_workers(workers, "make_executor")
    return SerialExecutor() if n == 1 else ProcessExecutor(n)


__all__ = ["Executor", "SerialExecutor", "ProcessExecutor", "DaskExecutor", "make_executor",
           "MissingDependencyError", "split_chunks", "THREAD_VARIABLES", "PRELOAD",
           "start_method", "worker_blas_threads", "worker_environment"]
