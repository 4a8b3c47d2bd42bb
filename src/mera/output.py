"""Turning results into JSON-ready dicts and readable tables; atomic file output."""

from __future__ import annotations

import errno
import json
import math
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import numpy as np


def jsonable(value: Any) -> Any:
    """numpy arrays/scalars -> lists/floats; NaN and inf -> None (JSON has neither)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def dumps(data: dict[str, Any]) -> str:
    return json.dumps(jsonable(data), indent=2)


def table(rows: list[list[Any]], header: list[str] | None = None) -> str:
    """A plain left-aligned text table."""
    cells = [[_fmt(c) for c in row] for row in ([header] if header else []) + rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(cells[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in cells]
    if header:
        lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def _fmt(value: Any) -> str:
    if isinstance(value, (float, np.floating)):
        if not math.isfinite(value):
            return "-"
        return f"{value:.6g}"
    if isinstance(value, (list, tuple, np.ndarray)):
        return "(" + ", ".join(_fmt(v) for v in value) + ")"
    return str(value)


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary file beside ``path`` to write; when the block succeeds it replaces
    ``path`` (with the permissions a plain ``open()`` would give), otherwise it is removed.
    No reader ever sees a half-written file."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}-", suffix=path.suffix, dir=path.parent)
    except OSError as err:
        raise OSError(err.errno, err.strerror, str(path)) from None
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600
        os.replace(tmp, path)
    except OSError as err:
        Path(tmp).unlink(missing_ok=True)
        # the user named ``path``, not our temporary file
        raise OSError(err.errno, err.strerror, str(path)) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write a text file so that no reader ever sees it half-written."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextmanager
def staged_directory(out: str | Path) -> Iterator[Path]:
    """Yield a scratch directory; on success its files are moved into ``out``.

    A new ``out`` appears by one rename, complete. Into an existing ``out`` the files are moved
    only after every target has been checked (no file where a directory goes, or the reverse),
    so a failed or interrupted run leaves ``out`` as it was: no half-written report.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OSError(errno.ENOTDIR, "exists and is not a directory", str(out))
    out.parent.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    try:
        yield scratch
        if not out.exists():
            os.chmod(scratch, 0o777 & ~_umask())  # mkdtemp makes 0700
            os.replace(scratch, out)
            return
        items = sorted(scratch.rglob("*"))
        for item in items:
            target = out / item.relative_to(scratch)
            if target.exists() and target.is_dir() != item.is_dir():
                kind = "a directory" if target.is_dir() else "a file"
                raise OSError(errno.EEXIST, f"is {kind} in the way", str(target))
        for item in items:
            target = out / item.relative_to(scratch)
            if item.is_dir():
                target.mkdir(parents=True, exist_ok=True)
            else:
                os.replace(item, target)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
