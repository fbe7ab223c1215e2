"""The processor time of a command and of every process it starts, read from ``/proc``.

A command's own resource usage counts only the children it waits for. ``quixote stories
learn`` starts its encoder and drawing processes from a fork server, which is ended at exit
without waiting for them, so their time is in no total. :func:`run_sampled` reads each
process's time from ``/proc/<pid>/stat`` while the command runs (every ``interval``
seconds) and keeps the last reading of each; what a process does in its last interval
before it ends is not counted. Linux only: elsewhere there is no reading (an empty dict).
"""

from __future__ import annotations

import os
import subprocess
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

__all__ = ["SampledRun", "run_sampled"]

PROC = Path("/proc")


@dataclass(frozen=True)
class SampledRun:
    """A finished command: its exit code, its output, its wall time in seconds, and the
    processor time (user and system, in seconds) of it and each process under it, by pid."""

    returncode: int
    stdout: str
    stderr: str
    wall: float
    cpu: dict[int, float]
    root: int
    """The command's own pid (a key of ``cpu`` when ``/proc`` was readable)."""


def run_sampled(command: Sequence[str], cwd: Path | None = None,
                interval: float = 0.5) -> SampledRun:
    """Run ``command`` to its end, reading the processor time of its process tree."""
    ticks = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    cpu: dict[int, float] = {}
    start = time.perf_counter()
    with subprocess.Popen(list(command), cwd=cwd, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True) as process:
        out: list[str] = []
        err: list[str] = []
        readers = _drained(process, out, err)
        while process.poll() is None:
            if PROC.is_dir():
                cpu.update(_tree_cpu(process.pid, ticks))
            time.sleep(interval)
        for reader in readers:
            reader.join()
    wall = time.perf_counter() - start
    return SampledRun(process.returncode, "".join(out), "".join(err), wall, cpu, process.pid)


def _drained(process: subprocess.Popen, out: list[str], err: list[str]):
    """Threads that read the command's output as it comes (a full pipe would stop it)."""
    readers = [threading.Thread(target=lambda s=stream, into=into: into.append(s.read()))
               for stream, into in ((process.stdout, out), (process.stderr, err))]
    for reader in readers:
        reader.start()
    return readers


def _tree_cpu(root: int, ticks: int) -> dict[int, float]:
    """Processor seconds of ``root`` and every process under it, now."""
    parent: dict[int, int] = {}
    seconds: dict[int, float] = {}
    for entry in PROC.iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:  # ended meanwhile
            continue
        fields = stat.rsplit(")", 1)[1].split()  # after "pid (name)"
        pid = int(entry.name)
        parent[pid] = int(fields[1])
        seconds[pid] = (int(fields[11]) + int(fields[12])) / ticks
    tree = {root}
    grew = True
    while grew:
        below = {pid for pid, ppid in parent.items() if ppid in tree} - tree
        grew = bool(below)
        tree |= below
    return {pid: seconds[pid] for pid in tree if pid in seconds}
