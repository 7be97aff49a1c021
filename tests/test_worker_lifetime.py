"""Worker processes die with their parent, SIGKILL included: a killed `ridelab tune` leaves
nothing running."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not Path("/proc").is_dir(),
                                reason="reads the process table from /proc (Linux)")


def _children(pid: int) -> list[int]:
    """Live (not zombie) processes whose parent is ``pid``, from /proc."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        state, ppid = fields[0], int(fields[1])
        if ppid == pid and state != "Z":
            out.append(int(d.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_sigkill_of_a_two_worker_tune_leaves_no_worker(tmp_path):
    """A 2-worker tune is killed with SIGKILL (no cleanup runs in it) once its workers are
    up; within 5 s no worker is left (they poll their parent every 0.5 s and the kernel
    signals them at its death)."""
    cmd = [sys.executable, "-m", "ridelab", "tune", "--workers", "2", "--generations", "200",
           "--population", "48", "--out", str(tmp_path / "run"), "--quiet"]
    parent = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              stdin=subprocess.DEVNULL)
    try:
        workers: list[int] = []
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            # the spawn context adds a resource tracker beside the two workers
            workers = [p for p in _children(parent.pid)
                       if "resource_tracker" not in Path(f"/proc/{p}/cmdline").read_text()]
            if len(workers) >= 2 or parent.poll() is not None:
                break
            time.sleep(0.2)
        assert parent.poll() is None, "the tune ended before its workers could be seen"
        assert len(workers) >= 2, workers
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait(timeout=10)
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and any(_alive(p) for p in workers):
            time.sleep(0.1)
        left = [p for p in workers if _alive(p)]
        assert not left, f"workers still running 5 s after the parent was killed: {left}"
    finally:
        if parent.poll() is None:
            parent.kill()
        for p in _children(parent.pid):
            try:
                os.kill(p, signal.SIGKILL)
            except OSError:
                pass
