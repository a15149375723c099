"""Run every benchmark (``benchmarks/bench_*.py``), each printing its figures as Markdown.

Usage: ``make bench`` (or ``.venv/bin/python benchmarks/run.py [NAME ...]`` for a subset, NAME
being the part after ``bench_``). Each module defines ``main() -> int`` (0: its targets are met).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path


def main(argv: list[str]) -> int:
    here = Path(__file__).parent
    modules = sorted(here.glob("bench_*.py"))
    if argv:
        modules = [m for m in modules if m.stem.removeprefix("bench_") in argv]
    status = 0
    for path in modules:
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        print(f"\n## {path.stem}\n", flush=True)
        status |= int(module.main() or 0)
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
