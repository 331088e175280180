"""The memory this machine can give a run or a reader (to refuse work that cannot fit, before starting it)."""
from __future__ import annotations

import os

GIB = 2**30
USABLE_FRACTION = 0.8  # of the memory available now: the rest is left to the system and the kernels' runtime


def available_bytes() -> int:
    """Memory available now (MemAvailable of /proc/meminfo; the physical memory where that cannot be read)."""
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def limit_bytes() -> int:
    """The most a run or a reader may plan to hold in memory."""
    return int(USABLE_FRACTION * available_bytes())


def gib(n_bytes: float) -> str:
    return f"{n_bytes / GIB:.2f} GiB"
