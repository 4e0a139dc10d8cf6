"""Worker pools that are safe to open from a process that has already rendered.

Forking a process holding an EGL context and the renderer's threads deadlocked its children (seen in
`mjhot bench task`), so pools start their workers with ``spawn``.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from typing import Any


def process_pool(workers: int, **kwargs: Any) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"), **kwargs)
