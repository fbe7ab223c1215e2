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
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

__all__ = ["SampledRun", "process_seconds", "run_sampled"]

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
    cpu: dict[int, float] = {}
    start = time.perf_counter()
    with subprocess.Popen(list(command), cwd=cwd, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True) as process:
        while True:
            if PROC.is_dir():
                cpu.update(_tree_cpu(process.pid))
            try:  # waiting this way loses no output (subprocess's documentation)
                stdout, stderr = process.communicate(timeout=interval)
                break
            except subprocess.TimeoutExpired:
                continue
    wall = time.perf_counter() - start
    return SampledRun(process.returncode, stdout, stderr, wall, cpu, process.pid)


def process_seconds(pid: int | str) -> float:
    """The processor time (user and system, in seconds) process ``pid`` has used so far;
    OSError once it has ended."""
    fields = (PROC / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()  # after "(name)"
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _tree_cpu(root: int) -> dict[int, float]:
    """Processor seconds of ``root`` and every process under it, now."""
    parent: dict[int, int] = {}
    for entry in PROC.iterdir():
        if entry.name.isdigit():
            try:
                parent[int(entry.name)] = int((entry / "stat").read_text()
                                              .rsplit(")", 1)[1].split()[1])
            except OSError:  # ended meanwhile
                continue
    tree = {root}
    below = {pid for pid, ppid in parent.items() if ppid in tree}
    while below - tree:
        tree |= below
        below = {pid for pid, ppid in parent.items() if ppid in tree}
    seconds = {}
    for pid in tree:
        try:
            seconds[pid] = process_seconds(pid)
        except OSError:
            continue
    return seconds
