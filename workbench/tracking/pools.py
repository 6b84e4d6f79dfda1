"""Where frames are worked on at once: a pool of threads or of worker processes.

Detection (:func:`workbench.tracking.detect.detect_frames`) and chunked tracking
(:mod:`workbench.tracking.chunks`) hand frames to a pool. Threads share the frames and
start at once, but the detectors' numpy work on small arrays (a few beads' patches at a
time) holds the GIL for much of a frame, so two threads detect well under twice as
fast; worker processes do not share a GIL, at the price of a start-up (the workbench
imported once per pool) and of sending each frame to a worker.
"""

from __future__ import annotations

import multiprocessing
import threading
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from multiprocessing.context import BaseContext

from workbench.errors import ConfigError

__all__ = ["POOLS", "checked_pool", "executor", "process_context"]

#: The pools frames can be detected on: ``"threads"`` (one process) or ``"processes"``.
POOLS = ("threads", "processes")


def checked_pool(pool: str) -> str:
    """Return ``pool`` when it names a pool of :data:`POOLS`; else raise, naming the choices.

    Parameters
    ----------
    pool : str
        ``"threads"`` or ``"processes"``.

    Returns
    -------
    str
        ``pool`` itself.

    Raises
    ------
    ConfigError
        Any other value.

    Examples
    --------
    >>> checked_pool("processes")
    'processes'
    """
    if pool not in POOLS:
        raise ConfigError(f"unknown worker pool {pool!r}; expected one of {POOLS}")
    return pool


def process_context(preload: str) -> BaseContext:
    """Return the start method of worker processes: fork in a one-thread process, else a fork server.

    fork copies this process at once (nothing imported again) but is unsafe beside other
    threads (a progress bar's refresh, a thread pool); a fork server, whose children fork
    from one process that imported ``preload`` once, is the safe alternative, and spawn
    where neither exists.

    Parameters
    ----------
    preload : str
        The module the workers run (imported once by a fork server).

    Returns
    -------
    multiprocessing.context.BaseContext
        The context to give ``ProcessPoolExecutor(mp_context=...)``.

    Examples
    --------
    >>> process_context("workbench.tracking.detect").get_start_method() in ("fork", "forkserver", "spawn")
    True
    """
    methods = multiprocessing.get_all_start_methods()
    method = "fork" if "fork" in methods and threading.active_count() == 1 else "forkserver"
    if method not in methods:
        method = "spawn"
    ctx = multiprocessing.get_context(method)
    if method == "forkserver":
        ctx.set_forkserver_preload([preload])
    return ctx


def executor(pool: str, workers: int, preload: str) -> Executor:
    """Return a pool of ``workers`` threads or processes (``pool``) running the module ``preload``.

    Parameters
    ----------
    pool : {"threads", "processes"}
        Which pool (:data:`POOLS`).
    workers : int
        Threads or processes (>= 1).
    preload : str
        The module whose functions the pool runs, for a fork server (:func:`process_context`).

    Returns
    -------
    concurrent.futures.Executor
        A ``ThreadPoolExecutor`` or ``ProcessPoolExecutor``; the caller shuts it down.

    Raises
    ------
    ConfigError
        An unknown ``pool``.

    Examples
    --------
    >>> with executor("threads", 2, "workbench.tracking.detect") as ex:
    ...     ex.submit(sum, [1, 2]).result()
    3
    """
    if checked_pool(pool) == "threads":
        return ThreadPoolExecutor(workers, thread_name_prefix="detect")
    return ProcessPoolExecutor(max_workers=workers, mp_context=process_context(preload))
