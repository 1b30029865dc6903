"""Where a sweep's tasks run: in this process, a local process pool, or a Dask cluster.

:func:`execute` yields each task's record as it finishes. Process-pool workers die with
the sweep's process, so a killed sweep leaves none computing (docs/reliability.md). This
module knows nothing of what a task computes: :func:`scara_ocp.studies.sweep.run_task`
does, and is passed in.
"""

from __future__ import annotations

import os
import sys
from typing import Callable, Iterator

from ..errors import MissingDependency

EXECUTORS = ("serial", "process", "dask")


def execute(run: Callable, sweep, todo: list[dict], executor: str, scheduler: str | None,
            max_workers: int | None) -> Iterator[dict]:
    """Records of ``run(sweep, values)`` for every task in ``todo``, as they finish."""
    if not todo:
        return
    if executor == "serial":
        for values in todo:
            yield run(sweep, values)
        return
    if executor == "process":
        from concurrent.futures import ProcessPoolExecutor, as_completed
        pool = ProcessPoolExecutor(max_workers=max_workers or os.cpu_count(),
                                   initializer=_die_with_parent,
                                   initargs=(os.getpid(),))
        try:
            futures = [pool.submit(run, sweep, values) for values in todo]
            for future in as_completed(futures):
                yield future.result()
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        return
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise MissingDependency("the dask executor needs the sweep extra: pip install "
                                "'scara_ocp[sweep]' (dask[distributed])") from None
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=max_workers or 2, threads_per_worker=1,
                               processes=True, dashboard_address=None)
    client = Client(scheduler if scheduler is not None else cluster)
    try:
        futures = [client.submit(run, sweep, values, pure=False) for values in todo]
        for future in as_completed(futures):
            yield future.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _die_with_parent(sweep_pid: int) -> None:
    """Process-pool initializer: end this worker when the sweep's process dies.

    A SIGKILLed sweep runs no clean-up, so without this its workers would keep
    computing, orphaned. On Linux the kernel sends SIGKILL (``prctl(PR_SET_PDEATHSIG)``)
    the moment the parent dies; everywhere a daemon thread also checks once a second
    that the parent is still the one that started the worker.
    """
    import signal
    import threading
    import time

    parent = os.getppid()
    if sys.platform.startswith("linux"):
        import ctypes
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
        except (OSError, AttributeError):  # no prctl: the watchdog still runs
            pass
    import multiprocessing
    # A forked worker's parent is the sweep: if it is not, the sweep died before prctl.
    if multiprocessing.get_start_method() == "fork" and parent != sweep_pid:
        os._exit(1)

    def watchdog():
        while True:
            time.sleep(1.0)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watchdog, name="scara_ocp-parent-watchdog", daemon=True).start()


