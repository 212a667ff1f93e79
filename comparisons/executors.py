"""Where work items run: in this process, in local worker processes, or on a Dask cluster.

``stream(fn, items, ...)`` yields ``fn(item)`` for every item as each finishes (in
completion order when parallel). ``fn`` and the items must be picklable (a module-level
function and plain data) so that processes and Dask workers can receive them.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Literal

from .errors import UsageError

Executor = Literal["local", "dask"]


def check(workers: int, executor: str, scheduler: str | None) -> None:
    """Validate the --jobs / --executor / --scheduler combination.

    Raises:
        UsageError: workers < 1, an unknown executor, or a scheduler without Dask.
    """
    if workers < 1:
        raise UsageError(f"--jobs must be >= 1, got {workers}")
    if executor not in ("local", "dask"):
        raise UsageError(f"--executor must be 'local' or 'dask', got {executor!r}")
    if scheduler and executor != "dask":
        raise UsageError("--scheduler needs --executor dask")


def _local(fn: Callable, items: Sequence, workers: int) -> Iterator[Any]:
    if workers <= 1:
        for item in items:
            yield fn(item)
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # fork: workers inherit the imported model and registered methods (no re-import cost)
    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                               initializer=_ignore_sigint)
    try:
        futures = [pool.submit(fn, item) for item in items]
        for fut in as_completed(futures):
            yield fut.result()
    except BaseException:  # Ctrl-C, an error, or the consumer stopped: end the workers now
        _stop_workers(pool)
        raise
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


def _ignore_sigint() -> None:
    """Worker initializer. Ctrl-C reaches every process of the terminal's group: a worker
    that took it printed a traceback, and one inside a solve finished the solve first. The
    main process ends the workers instead (``_stop_workers``). On Linux a worker also ends
    when the main process dies without ending it (SIGKILL): it went on solving the queued
    items, writing logs that no row would name (crash audit, 2026-12-21)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the command's handler (cli), forked
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: orphans finish their item and stop
        pass


def _stop_workers(pool, grace_s: float = 2.0) -> None:
    """Cancel the queued items and end the worker processes: SIGTERM, then SIGKILL for
    any still alive after ``grace_s``. A running item's output is lost (never written
    half: logs and the results table are renamed into place whole)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    try:
        for proc in procs:
            proc.join(grace_s)
    except KeyboardInterrupt:  # Ctrl-C again while waiting: no more waiting
        grace_s = 0.0
        raise
    finally:
        for proc in procs:
            if proc.is_alive():
                proc.kill()
                proc.join(max(grace_s, 0.5))


def _dask(fn: Callable, items: Sequence, scheduler: str | None, workers: int) -> Iterator[Any]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise UsageError("--executor dask needs dask[distributed]: pip install "
                         "'gaitbench[dask]'") from None
    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, ValueError, TimeoutError) as exc:  # a bad address, nobody listening
            raise UsageError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler "
                             f"({type(exc).__name__}: {str(exc).splitlines()[0]})") from None
    else:
        with _sigint_ignored():  # the workers it spawns keep ignoring the terminal's Ctrl-C
            cluster = LocalCluster(n_workers=max(workers, 1), threads_per_worker=1,
                                   host="127.0.0.1", dashboard_address=None)
        client = Client(cluster)
    try:
        futures = [client.submit(fn, item, pure=False) for item in items]
        for fut in as_completed(futures):
            yield fut.result()
    except BaseException:
        import logging

        # stopped early: the nanny kills a worker inside a solve after a few seconds, and
        # its warnings about that are no news
        logging.getLogger("distributed").setLevel(logging.ERROR)
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while a local Dask cluster starts its worker processes: they
    inherit the disposition (Python then installs no KeyboardInterrupt handler), so a
    Ctrl-C at the terminal reaches only this process, which closes the cluster. Before, every
    worker printed a KeyboardInterrupt traceback."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def stream(fn: Callable, items: Sequence, *, workers: int = 1, executor: Executor = "local",
           scheduler: str | None = None) -> Iterator[Any]:
    """``fn(item)`` for each item as it finishes.

    Args:
        fn: module-level function of one item.
        items: the work items.
        workers: local processes (``local``) or local-cluster workers (``dask`` without a
            scheduler); 1 runs in this process.
        executor: 'local' or 'dask'.
        scheduler: address of a running Dask scheduler (e.g. tcp://127.0.0.1:8786); None
            starts a local cluster on loopback.
    """
    check(workers, executor, scheduler)
    if executor == "dask":
        return _dask(fn, items, scheduler, workers)
    return _local(fn, items, workers)
