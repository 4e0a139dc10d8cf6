"""Worker pools that are safe to open from a process that has already rendered, and that die with it.

Forking a process holding an EGL context and the renderer's threads deadlocked its children (seen in
`mjhot bench task`), so pools start their workers with ``spawn``. A spawned worker in the middle of a long
episode does not notice that its parent was killed (it only reads the task pipe between tasks), and such
orphans went on rendering for most of an hour, stealing the CPU from whatever ran next: each worker
therefore watches its parent and exits when the parent is gone, and a pool left by an exception (Ctrl-C
included) terminates its workers instead of waiting for their running tasks.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from typing import Any

PARENT_POLL_S = 1.0


def _exit_when_orphaned(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os._exit(1)


def _start_worker(parent: int, initializer: Callable[..., Any] | None, initargs: tuple) -> None:
    threading.Thread(target=_exit_when_orphaned, args=(parent,), name="parent-watch", daemon=True).start()
    if initializer is not None:
        initializer(*initargs)


class WorkerPool(ProcessPoolExecutor):
    """A ``spawn`` process pool whose workers exit with their parent; leaving its ``with`` block by an
    exception terminates the workers at once (their running tasks are lost, finished ones were returned)."""

    def __init__(
        self,
        workers: int,
        initializer: Callable[..., Any] | None = None,
        initargs: tuple = (),
        **kwargs: Any,
    ) -> None:
        super().__init__(
            workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_start_worker,
            initargs=(os.getpid(), initializer, tuple(initargs)),
            **kwargs,
        )

    def terminate(self) -> None:
        processes = list((self._processes or {}).values())
        self.shutdown(wait=False, cancel_futures=True)
        for p in processes:
            if p.is_alive():
                p.terminate()
        for p in processes:
            p.join(timeout=5)

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> bool:
        if exc_type is not None:
            self.terminate()
            return False
        return bool(super().__exit__(exc_type, exc, tb))


def process_pool(workers: int, **kwargs: Any) -> WorkerPool:
    return WorkerPool(workers, **kwargs)
