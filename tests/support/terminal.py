"""Running ``syncguard`` with its standard error on a pseudo-terminal (so the progress bar is
drawn), and a scenario whose τ^0 takes minutes (for budgets and Ctrl-C)."""

from __future__ import annotations

import os
import pty
import select
import subprocess
import sys
from pathlib import Path

SLOW = """\
# τ^0 takes minutes: three agents, four far-apart sites, 60 steps on a 40×40 grid
format: syncguard/1
name: slow-plan
horizon: 60
graph:
  grid: {width: 40, height: 40}
agents:
  A: {kind: uav, start: "0,0"}
  B: {kind: uav, start: "39,39"}
  C: {kind: uav, start: "0,39"}
tasks:
  - {id: s1, at: ["30,30"]}
  - {id: s2, at: ["5,35"]}
  - {id: s3, at: ["35,5"]}
  - {id: s4, at: ["20,20"]}
check:
  - {property: plan}
"""


def run_with_tty_stderr(args: list[str], cwd: Path, env: dict[str, str]) -> tuple[int, str, bytes]:
    """Run ``python -m syncguard ARGS`` with standard error on a pty; returns the exit code,
    what the terminal showed and standard output."""
    master, slave = pty.openpty()
    proc = subprocess.Popen(
        [sys.executable, "-m", "syncguard", *args],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=slave,
    )
    os.close(slave)
    chunks = []
    try:
        while True:
            ready, _, _ = select.select([master], [], [], 0.2)
            if ready:
                try:
                    data = os.read(master, 4096)
                except OSError:
                    break
                if not data:
                    break
                chunks.append(data)
            elif proc.poll() is not None:
                break
        out, _ = proc.communicate(timeout=60)
    finally:
        os.close(master)
    return proc.returncode, b"".join(chunks).decode("utf-8", "replace"), out
