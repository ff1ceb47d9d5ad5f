"""The shared ends of the benchmark scripts that write a JSON report and print its table.

A script ``benchmarks/NAME.py`` starts its report with :func:`header` (the command that
made it and the date), writes it with :func:`save`, and ends with :func:`cli`, which
either runs its ``main`` or, as ``python benchmarks/NAME.py --markdown REPORT.json``,
prints the table of a report written before.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from pathlib import Path


def header(script: str, argv: list[str] | None) -> dict:
    """``command`` (as typed: ``python benchmarks/NAME.py`` and the arguments, ``argv`` or
    the command line's) and ``date`` of a report."""
    args = sys.argv[1:] if argv is None else argv
    return {"command": " ".join(["python", f"benchmarks/{Path(script).name}", *args]),
            "date": time.strftime("%Y-%m-%d %H:%M")}


def save(report: dict, path: str | Path, table: str) -> None:
    """Write ``report`` as JSON to ``path`` (its folder made if missing), print ``table``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=1) + "\n")
    print(table)


def cli(main: Callable[[], object], table: Callable[[dict], str],
        flag: str = "--markdown") -> None:
    """``SCRIPT FLAG REPORT.json`` prints ``table`` of that report; anything else runs
    ``main``."""
    if len(sys.argv) == 3 and sys.argv[1] == flag:
        print(table(json.loads(Path(sys.argv[2]).read_text())))
    else:
        main()
