"""A local study pool's workers die with the study process (issue #13, item 7)."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

# the study's parent: a pool of two workers, each busy in a task far longer than the test waits
PARENT = textwrap.dedent("""
    import json, sys, time
    from blastfsi.tools.study.executors import local_pool

    pool = local_pool(2)
    futures = [pool.submit(time.sleep, 120) for _ in range(2)]
    while len(pool._processes) < 2 or any(p.pid is None for p in pool._processes.values()):
        time.sleep(0.05)
    time.sleep(1.0)  # let both workers run their initializer and start their task
    print(json.dumps([p.pid for p in pool._processes.values()]), flush=True)
    time.sleep(120)
""")

GONE_WITHIN = 5.0  # s: the brief's "within a few seconds" (prctl acts at once; a watcher in 0.5 s)


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie that no one reaped has ended)."""
    try:
        with open(f"/proc/{pid}/status") as fh:
            return not any(line.startswith("State:") and "Z" in line.split()[1] for line in fh)
    except FileNotFoundError:
        return False
    except OSError:  # no /proc: ask the kernel
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return True


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_killing_the_study_parent_ends_its_workers():
    parent = subprocess.Popen([sys.executable, "-c", PARENT], stdout=subprocess.PIPE, text=True,
                              env=dict(os.environ, NUMBA_NUM_THREADS="1"))
    workers = []
    try:
        workers = json.loads(parent.stdout.readline())
        assert len(workers) == 2 and all(alive(pid) for pid in workers)
        parent.send_signal(signal.SIGKILL)
        parent.wait(10)
        deadline = time.monotonic() + GONE_WITHIN
        while time.monotonic() < deadline and any(alive(pid) for pid in workers):
            time.sleep(0.1)
        assert not any(alive(pid) for pid in workers), "workers outlived their parent"
    finally:
        parent.kill()
        for pid in workers:  # only the workers this test started, by pid
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
