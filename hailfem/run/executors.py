"""Where stones run: serial, a local process pool, or Dask, all as concurrent.futures.

Dask is the optional ``dask`` extra, imported only when asked for: ``--dask`` starts
a local cluster, ``--scheduler ADDRESS`` joins an existing one.  A single stone
runs on one thread; parallelism is stones side by side.

No orphans: process-pool workers and the workers of a local Dask cluster exit when the
process that started them dies, whatever killed it (SIGKILL included): on Linux through
``prctl(PR_SET_PDEATHSIG, SIGKILL)``, everywhere through a thread that exits the worker
when its parent pid changes (:func:`watch_parent`).
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import contextmanager

from hailfem.errors import UsageError

__all__ = [
    "SerialExecutor",
    "make_executor",
    "connect",
    "executor_capacity",
    "watch_parent",
    "EXECUTORS",
    "CONNECT_TIMEOUT_S",
]

CONNECT_TIMEOUT_S = 5.0
_SCHEMES = ("tcp://", "tls://", "inproc://", "ucx://", "ws://", "wss://")

EXECUTORS = ("serial", "process", "dask")


class SerialExecutor(Executor):
    """Runs each task at submission, in this process (debugging, tests, one stone)."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        fut: Future = Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as e:  # noqa: BLE001 - handed to the caller through the future
            fut.set_exception(e)
        return fut


_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
PARENT_POLL_S = 1.0


def watch_parent(parent_pid: int | None = None, poll_s: float = PARENT_POLL_S) -> None:
    """Make this process exit as soon as its parent ``parent_pid`` (default: the current
    parent) dies, however it died.

    Linux: the kernel sends SIGKILL on the parent's death (``PR_SET_PDEATHSIG``; the parent is
    the *thread* that started this process, so start workers from a thread that lives as long
    as the pool, as :func:`make_executor` does).  Everywhere: a daemon thread checks
    ``os.getppid()`` every ``poll_s`` seconds and calls ``os._exit`` once it changed.
    """
    parent = os.getppid() if parent_pid is None else parent_pid
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass  # the thread below still works
    if os.getppid() != parent:  # the parent died before the kernel could be told
        os._exit(1)

    def poll() -> None:
        while True:
            time.sleep(poll_s)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=poll, name="hailfem-parent-watch", daemon=True).start()


def _worker_init(parent_pid: int) -> None:
    """Process-pool worker set-up: one thread, one-line warnings, and exit with the parent."""
    import warnings

    from hailfem.errors import one_line_format

    os.environ["NUMBA_NUM_THREADS"] = "1"
    os.environ["OMP_NUM_THREADS"] = "1"
    warnings.formatwarning = one_line_format()
    # Ctrl-C reaches the whole process group: the parent stops the pool (make_executor), so a
    # worker neither dies printing a traceback nor stops a stone half way on its own
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    watch_parent(parent_pid)


def _parent_watch_plugin():
    """A Dask worker plugin installing :func:`watch_parent` in each worker process (whose
    parent is the process of the local cluster)."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class ParentWatch(WorkerPlugin):
        name = "hailfem-parent-watch"
        idempotent = True

        def setup(self, worker) -> None:
            from hailfem.run.executors import watch_parent

            watch_parent()

    return ParentWatch()


def executor_capacity(executor: Executor) -> int:
    """How many stones ``executor`` runs at once (its workers; 1 for the serial executor)."""
    n = getattr(executor, "hailfem_capacity", None) or getattr(executor, "_max_workers", None)
    if n:
        return int(n)
    if isinstance(executor, SerialExecutor):
        return 1
    return os.cpu_count() or 1


def connect(address: str, timeout: float = CONNECT_TIMEOUT_S):
    """A Dask client of the scheduler at ``address`` (``tcp://host:port``), or a UsageError
    within ``timeout`` seconds naming what is wrong."""
    from distributed import Client

    if not address.startswith(_SCHEMES) or ":" not in address.split("://", 1)[1]:
        raise UsageError(
            f"scheduler address {address!r} is not a Dask address: use tcp://HOST:PORT "
            "(the address `dask scheduler` prints)"
        )
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError) as e:
        raise UsageError(
            f"cannot reach the Dask scheduler at {address} within {timeout:g} s "
            f"({type(e).__name__}): is `dask scheduler` running there?"
        ) from None


@contextmanager
def make_executor(kind: str = "process", workers: int | None = None, scheduler: str | None = None):
    """A context-managed :class:`concurrent.futures.Executor`.

    ``process`` uses ``workers`` processes (default: all cores) started with
    ``spawn`` (gmsh and numba are not fork-safe with threads); ``dask`` uses
    ``scheduler`` or a local cluster of ``workers`` single-threaded processes.
    """
    if kind not in EXECUTORS:
        raise UsageError(f"executor {kind!r} is unknown: use one of {EXECUTORS}")
    if kind == "serial":
        yield SerialExecutor()
        return
    n = workers or os.cpu_count() or 1
    if kind == "process":
        ctx = multiprocessing.get_context("spawn")
        ex = ProcessPoolExecutor(
            max_workers=n, mp_context=ctx, initializer=_worker_init, initargs=(os.getpid(),)
        )
        try:
            yield ex
        except BaseException:
            _stop_pool(ex)  # interrupted or failed: stones still running are not waited for
            raise
        # every task is done: the workers' exit (0.2 s) overlaps what the caller does next;
        # the interpreter joins them before it exits
        ex.shutdown(wait=False)
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise UsageError("Dask is not installed: pip install 'hailfem[dask]'") from None
    if scheduler:
        client = connect(scheduler)
        cluster = None
    else:
        cluster = LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
        client.register_plugin(_parent_watch_plugin())
    try:
        ex = client.get_executor()
        ex.hailfem_capacity = n if cluster is not None else _dask_threads(client)
        yield ex
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _dask_threads(client) -> int:
    """Worker threads of the cluster behind ``client`` (at least 1)."""
    try:
        workers = client.scheduler_info().get("workers", {})
        return max(1, sum(int(w.get("nthreads", 1)) for w in workers.values()))
    except Exception:  # noqa: BLE001 - a capacity guess must not stop a run
        return os.cpu_count() or 1


def _stop_pool(ex: ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the workers now (finished stones are stored)."""
    procs = list((getattr(ex, "_processes", None) or {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(timeout=5)
