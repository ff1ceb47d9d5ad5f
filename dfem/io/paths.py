"""Paths checked before any work: an output folder that can be made or written into, an
output file that can be written, an input file that can be read.

Each check raises :class:`~dfem.errors.DfemInputError` naming the option and the path, so
``dfem`` ends with one ``error:`` line and exit status 2 before it meshes or runs anything
(not with a traceback after the work, when the results cannot be written).
"""

from __future__ import annotations

import os
from pathlib import Path

from dfem.errors import DfemInputError


def _nearest_existing(p: Path) -> Path:
    a = p.absolute()
    while not a.exists() and a != a.parent:
        a = a.parent
    return a


def check_output_folder(path: str | Path, key: str = "--out") -> Path:
    """``path`` is a folder, or can be made: it is no file, and its nearest existing
    ancestor is a writable folder. Returns it as a Path."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise DfemInputError(key, str(path),
                             "an output folder (this is an existing file, not a folder)")
    a = _nearest_existing(p)
    if not a.is_dir():
        raise DfemInputError(key, str(path), f"an output folder ({a} is a file, not a folder)")
    if not os.access(a, os.W_OK | os.X_OK):
        raise DfemInputError(key, str(path), f"an output folder that can be written ({a} is"
                                             " not writable)")
    return p


def check_output_file(path: str | Path, key: str) -> Path:
    """``path`` can be written as a file: it is no folder and its folder exists (or can be
    made) and is writable."""
    p = Path(path)
    if p.is_dir():
        raise DfemInputError(key, str(path), "a file path (this is a folder)")
    check_output_folder(p.parent, key=key)
    return p


def check_input_file(path: str | Path, key: str) -> Path:
    """``path`` is an existing, readable file."""
    p = Path(path)
    if not p.exists():
        raise DfemInputError(key, str(path), "an existing file (there is none)")
    if p.is_dir():
        raise DfemInputError(key, str(path), "a file (this is a folder)")
    if not os.access(p, os.R_OK):
        raise DfemInputError(key, str(path), "a file that can be read")
    return p


def check_input_path(path: str | Path, key: str) -> Path:
    """``path`` exists (a file or a folder)."""
    p = Path(path)
    if not p.exists():
        raise DfemInputError(key, str(path), "an existing file or folder (there is none)")
    return p
