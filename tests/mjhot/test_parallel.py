import os
import signal
import subprocess
import sys
import time

import pytest

from mjhot.parallel import process_pool


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A zombie (dead, not yet reaped) counts as gone.
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def _wait_gone(pid: int, timeout_s: float = 15.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if not _alive(pid):
            return True
        time.sleep(0.2)
    return False


def test_pool_runs_its_initializer_and_tasks():
    with process_pool(1, initializer=os.putenv, initargs=("MJHOT_POOL_TEST", "set")) as pool:
        # putenv changes the process environment, which a child inherits: ask a shell in the worker.
        out = pool.submit(subprocess.check_output, ["sh", "-c", "echo $MJHOT_POOL_TEST"], text=True).result()
    assert out.strip() == "set"


def test_an_exception_in_the_block_terminates_busy_workers():
    with pytest.raises(KeyboardInterrupt):
        with process_pool(1) as pool:
            pid = pool.submit(os.getpid).result()
            pool.submit(time.sleep, 120)
            raise KeyboardInterrupt
    assert _wait_gone(pid), "the worker still runs its task after the pool was left by an exception"


PARENT = """
import os, sys, time
from mjhot.parallel import process_pool
pool = process_pool(1)
print(pool.submit(os.getpid).result(), flush=True)
pool.submit(time.sleep, 120)
time.sleep(120)
"""


def test_workers_exit_when_their_parent_is_killed():
    parent = subprocess.Popen([sys.executable, "-c", PARENT], stdout=subprocess.PIPE, text=True)
    try:
        worker = int(parent.stdout.readline())
        assert _alive(worker)
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=10)
        assert _wait_gone(worker), "a busy worker outlived its killed parent"
    finally:
        parent.kill()
