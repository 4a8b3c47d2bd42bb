"""Test helper: the processes of a process group that still run (from /proc, Linux)."""

from __future__ import annotations

import os


def alive_in_group(group: int) -> list[int]:
    """Processes of process group ``group`` that still run (zombies left aside)."""
    alive = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
        except OSError:
            continue  # ended while we looked
        if int(fields[2]) == group and fields[0] != "Z":
            alive.append(int(entry))
    return alive
