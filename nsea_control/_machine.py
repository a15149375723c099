"""What the machine has: the figures the up-front budget checks compare a run against (a leaf)."""

from __future__ import annotations

import os

__all__ = ["available_memory_bytes"]


def available_memory_bytes() -> float:
    """Memory this machine has available [bytes] (half the physical memory if unknown)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return 1024.0 * float(line.split()[1])
    except OSError:
        pass
    try:
        return 0.5 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 8e9
