"""Files written whole or not at all: the one place every writer of the package goes through."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path


def write_atomic(path: str | Path, write: Callable[[Path], object]) -> Path:
    """Write ``path`` by calling ``write`` on a temporary name beside it, then renaming it into
    place: a reader never sees a half-written file, and a failure (or Ctrl-C) leaves the old file
    as it was and no temporary behind. Returns the path."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        tmp.replace(path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
