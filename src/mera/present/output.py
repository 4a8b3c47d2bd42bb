"""Turning results into JSON-ready dicts and readable tables; atomic file output."""

from __future__ import annotations

import errno
import hashlib
import json
import math
import os
import shutil
import stat
import sys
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


def describe_load(load) -> str:
    """A tip load in words, forces to 4 significant digits; a downward load that is the weight of
    a round mass (a payload in kg, weighing m g with g = 9.80665 m/s²) names the mass too, so
    the paper's payload reads "payload 1 kg (9.807 N)" wherever it is shown.

    Examples
    --------
    >>> from mera.present.output import describe_load
    >>> describe_load((0.0, -9.80665)), describe_load((0.0, -9.8)), describe_load((3.0, 0.0))
    ('payload 1 kg (9.807 N)', 'payload 9.8 N', 'tip load (3, 0) N')
    """
    from ..design import GRAVITY

    wx, wy = (float(v) for v in load)
    if wx == 0 and wy == 0:
        return "self-weight only"
    if wx == 0 and wy < 0:
        mass = -wy / GRAVITY
        if abs(mass - round(mass, 3)) < 1e-9 * max(1.0, mass):
            return f"payload {round(mass, 3):g} kg ({-wy:.4g} N)"
        return f"payload {-wy:.4g} N"
    return f"tip load ({wx:.4g}, {wy:.4g}) N"


def with_self_weight(load) -> str:
    """What a curve drawn under the tip load ``load`` carries: the frame's own weight always,
    plus the load (:func:`describe_load`) when there is one."""
    words = describe_load(load)
    return words if words == "self-weight only" else f"self-weight + {words}"


def lock_sentence(verdict_data: dict) -> str:
    """What locks, in one sentence, for a verdict without a stable branch (``verdict_data``:
    :meth:`mera.analysis.verdict.Verdict.to_dict`): the figures that would show the branch's
    margins show this instead, in the report and in the app (issue 23).

    Examples
    --------
    >>> from mera.present.output import lock_sentence
    >>> lock_sentence({"verdict": "no_equilibrium", "critical": None})
    'it has no stable equilibrium at its contracted posture: it locks before the arm moves.'
    """
    words = {
        "no_equilibrium": "it has no stable equilibrium at its contracted posture: it locks "
        "before the arm moves",
        "singular": "a segment is at or past 180° at its contracted posture: it locks before "
        "the arm moves",
    }
    text = words.get(verdict_data["verdict"], f"its verdict is {verdict_data['verdict']}")
    critical = (verdict_data.get("critical") or {}).get("clearance_under_load") or {}
    ga = critical.get("critical")
    if ga is not None:
        segment = critical.get("mode_segment")
        text += (
            f". It keeps a stable equilibrium up to a clearance of {ga * 1e6:.4g} µm under this "
            "load (mera critical)"
            + ("" if segment is None else f"; segment {segment} leads the snap")
        )
    return text + "."


def dumps(data: dict[str, Any]) -> str:
    return json.dumps(jsonable(data), indent=2)


#: A table shows this for a value that does not exist (JSON has ``null`` there).
MISSING = "—"
#: A table value below this fraction of its column's largest magnitude is round-off of zero.
ZERO_FRACTION = 1e-9
#: Significant digits of every number in a CLI table (JSON keeps full precision).
TABLE_DIGITS = 4


def table(
    rows: list[list[Any]],
    header: list[str] | None = None,
    missing: str | None = None,
    quantity_per_row: bool = False,
) -> str:
    """A plain left-aligned text table: every number to :data:`TABLE_DIGITS` significant digits;
    a value that is round-off of zero (an exact -0.0, or below :data:`ZERO_FRACTION` of its
    column's largest magnitude, e.g. 4.9e-14 beside 2868) shows ``0``; a missing value (None,
    NaN) shows :data:`MISSING`, and ``missing`` says why, once, in a line under the table.
    ``quantity_per_row``: each row is one quantity (a name-value table), so round-off is judged
    within a row, not against the column's unrelated values."""
    body = format_cells(rows, quantity_per_row)
    cells = ([[str(h) for h in header]] if header else []) + body
    if not cells:
        return ""
    widths = [max(len(row[i]) for row in cells) for i in range(len(cells[0]))]
    lines = [
        "  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() for row in cells
    ]
    if header:
        lines.insert(1, "  ".join("-" * w for w in widths))
    if missing is not None and any(MISSING in c for row in body for c in row):
        lines.append(f"{MISSING}: {missing}")
    return "\n".join(lines)


def format_cells(rows: list[list[Any]], quantity_per_row: bool = False) -> list[list[str]]:
    """The cells of a table as text, by the rule of :func:`table` (which the HTML report's tables
    share, so that a number reads the same in both)."""
    if quantity_per_row:
        return [
            [_fmt(c, s) for c, s in zip(row, _column_scales([row]), strict=True)] for row in rows
        ]
    scales = _column_scales(rows)
    return [[_fmt(c, scales[i]) for i, c in enumerate(row)] for row in rows]


def beside_limit(value: float | None, limit: float | None) -> float | str | None:
    """A value to show beside its limit (a peak torque beside the motors' 22 N·m): by the
        tables' rule, unless that would round it onto the limit; then with as many more digits
        as keep it on its own side (issue 23: a stopper's peak just under 22 N·m read "22", the
    motors' limit).
        Returns the value itself (a table formats it) or the text with more digits.

        Examples
        --------
        >>> from mera.present.output import beside_limit
        >>> beside_limit(21.99998, 22.0), beside_limit(22.00004, 22.0), beside_limit(18.5, 22.0)
        ('21.99998', '22.00004', 18.5)
    """
    if value is None or limit is None or not (math.isfinite(value) and math.isfinite(limit)):
        return value
    shown = float(_fmt(float(value)))
    if (value < limit) == (shown < limit) and (value > limit) == (shown > limit):
        return value
    for digits in range(TABLE_DIGITS + 1, 16):
        text = f"{value:.{digits}g}"
        if (float(text) < limit) == (value < limit) and (float(text) > limit) == (value > limit):
            return text
    return repr(float(value))


#: The columns of the solutions table: `mera solutions` and the report show the same.
SOLUTION_HEADER = [
    "solution",
    "change",
    "cost",
    "verdict",
    "peak motor torque (N·m)",
    "min margin (deg)",
    "stroke (m)",
    "extension ratio",
    "added mass (kg)",
    "critical Ga (µm)",
    "limit payload (× load)",
    "utilisation",
    "most loaded part",
]


def solution_cells(rows: list[dict], torque_limit: float | None) -> list[list]:
    """The cells of the solutions table (:data:`SOLUTION_HEADER`), the peak torque shown so
    that it never reads as the motors' limit (:func:`beside_limit`)."""
    return [
        [
            r["name"],
            r["change"],
            r["cost"],
            r["verdict"],
            beside_limit(r["peak_torque"], torque_limit),
            r["min_margin_deg"],
            r["stroke"],
            r["extension_ratio"],
            r["added_mass"],
            None if r["critical_clearance"] is None else r["critical_clearance"] * 1e6,
            r["limit_payload"],
            r["utilization"],
            r["limiting"] or "—",
        ]
        for r in rows
    ]


def vector_text(values: Any) -> str:
    """A vector in running text, shown to the resolution of its largest component: at
    :data:`TABLE_DIGITS` significant digits of that one, a component below half its last digit
    reads ``0`` (issue 23: a symmetric tip's x of -1.937e-08 mm beside -20.1 mm, and of
    -0.0009696 mm beside -31.2 mm, the solver's tolerance, read as values).

    Examples
    --------
    >>> from mera.present.output import vector_text
    >>> vector_text((6.12e-17, 0, -1)), vector_text((-0.0009696, -31.2)), vector_text((0.02, 31.2))
    ('(0, 0, -1)', '(0, -31.2)', '(0.02, 31.2)')
    """
    largest = max(_numbers(values), default=0.0)
    if largest == 0:
        return _fmt(tuple(values), 0.0)
    last_digit = 10.0 ** (math.floor(math.log10(largest)) - (TABLE_DIGITS - 1))
    shown = tuple(
        0.0 if isinstance(v, (int, float, np.number)) and abs(v) < 0.5 * last_digit else v
        for v in values
    )
    return _fmt(shown, largest)


def _numbers(value: Any) -> Iterator[float]:
    """The finite real numbers in one cell (a number, or a vector of them)."""
    if isinstance(value, (bool, np.bool_, str)) or value is None:
        return
    if isinstance(value, (list, tuple, np.ndarray)):
        for v in value:
            yield from _numbers(v)
    elif isinstance(value, (int, float, np.integer, np.floating)) and math.isfinite(value):
        yield abs(float(value))


def _column_scales(rows: list[list[Any]]) -> list[float]:
    """The largest magnitude of each column (0 for a column without numbers)."""
    width = max((len(r) for r in rows), default=0)
    return [
        max((v for r in rows if i < len(r) for v in _numbers(r[i])), default=0.0)
        for i in range(width)
    ]


def _fmt(value: Any, scale: float = 0.0) -> str:
    if value is None:
        return MISSING
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (float, np.floating)):
        value = float(value)
        if math.isnan(value):
            return MISSING
        if math.isinf(value):
            return "∞" if value > 0 else "-∞"
        if value == 0 or abs(value) < ZERO_FRACTION * scale:
            return "0"  # also an exact -0.0
        if 10**TABLE_DIGITS <= abs(value) < 1e6:  # 12350 reads better than 1.235e+04
            return str(int(round(value, TABLE_DIGITS - 1 - math.floor(math.log10(abs(value))))))
        return f"{value:.{TABLE_DIGITS}g}"
    if isinstance(value, (list, tuple, np.ndarray)):
        return (
            "(" + ", ".join(_fmt(v, scale) for v in np.ravel(np.asarray(value, dtype=object))) + ")"
        )
    return str(value)


#: Written into every output directory mera fills (report, analyze, sweep --plot-dir): the
#: files mera wrote there, each with its SHA-256. A later run writes into a non-empty
#: directory only if it holds this marker, and replaces a file there only if the marker
#: vouches for it (the file's hash is the one listed): a user's own ``report.html`` in a
#: folder is never taken for mera's (issue 25).
MARKER = ".mera-output"
#: The marker's ``format``; a marker without one (mera before issue 25 wrote a line of
#: text) vouches for no file.
MARKER_FORMAT = 1
#: Largest marker read, bytes (a report's marker is about 2 kB).
_MARKER_BYTES = 1024 * 1024
#: The path that means standard output, for the outputs that are text.
STDOUT = "-"


def _refuse(path: Path, code: int, reason: str) -> OSError:
    return OSError(code, reason, str(path))


def _unlinked_status(path: Path, what: str) -> os.stat_result | None:
    """The target's own status (None if there is none), refusing a symbolic link: renaming
    over it would replace the link, writing through it would write elsewhere."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return None
    except OSError as err:
        raise _refuse(path, err.errno or errno.EIO, err.strerror or str(err)) from None
    if stat.S_ISLNK(st.st_mode):
        raise _refuse(
            path,
            errno.EEXIST,
            "is a symbolic link: mera does not write through "
            f"or replace links (give the {what} itself)",
        )
    return st


def check_file_target(path: str | Path) -> None:
    """Refuse (OSError naming ``path``) an output file target that exists and is not a
    regular file: a symbolic link (even to a regular file), a directory, a device node, a
    FIFO or a socket. Renaming a finished file over any of these would replace it."""
    path = Path(path)
    st = _unlinked_status(path, "file")
    if st is None:
        return
    if stat.S_ISDIR(st.st_mode):
        raise _refuse(path, errno.EISDIR, "is a directory")
    if not stat.S_ISREG(st.st_mode):
        raise _refuse(
            path,
            errno.EEXIST,
            "exists and is not a regular file (a device, FIFO "
            "or socket): mera writes only regular files"
            + (f" (use '{STDOUT}' for standard output)" if path.is_char_device() else ""),
        )


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def file_sha256(path: str | Path) -> str:
    """The SHA-256 of a file's bytes, hex (what the :data:`MARKER` lists)."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _safe_relative(name: str) -> bool:
    """A marker entry that names a file inside the directory (no absolute path, no ``..``)."""
    parts = Path(name).parts
    return bool(parts) and not Path(name).is_absolute() and ".." not in parts


def read_marker(out: str | Path) -> dict[str, str] | None:
    """What the :data:`MARKER` of directory ``out`` vouches for: {relative path: SHA-256};
    None if there is no marker. A marker that is not one mera writes (not a regular file,
    not its JSON) is refused (OSError naming it): a user's file of that name vouches for
    nothing. A marker of an older mera (one line of text, no hashes) vouches for no file."""
    path = Path(out) / MARKER
    st = _unlinked_status(path, "file")
    if st is None:
        return None
    if not stat.S_ISREG(st.st_mode) or st.st_size > _MARKER_BYTES:
        raise _refuse(path, errno.EEXIST, "is not a marker file that mera writes")
    text = path.read_bytes().decode("utf-8", errors="replace")
    if text.startswith("written by mera"):  # before issue 25: no hashes, nothing vouched
        return {}
    try:
        data = json.loads(text)
    except ValueError:
        data = None
    files = data.get("files") if isinstance(data, dict) else None
    if (
        not isinstance(data, dict)
        or data.get("written_by") != "mera"
        or data.get("format") != MARKER_FORMAT
        or not isinstance(files, dict)
        or not all(isinstance(k, str) and isinstance(v, str) for k, v in files.items())
    ):
        raise _refuse(
            path,
            errno.EEXIST,
            "is not a marker that mera writes (it lists the files mera wrote, with their "
            "SHA-256): give a new or empty directory",
        )
    return {k: v for k, v in files.items() if _safe_relative(k)}


def marker_text(files: dict[str, str]) -> str:
    """The :data:`MARKER` of a directory that holds ``files`` ({relative path: SHA-256})."""
    return (
        json.dumps(
            {
                "written_by": "mera",
                "format": MARKER_FORMAT,
                "about": "the files mera wrote into this directory, with their SHA-256; "
                "a later mera run replaces only a file whose hash is listed here",
                "files": dict(sorted(files.items())),
            },
            indent=2,
        )
        + "\n"
    )


def _vouched(out: Path, name: str, manifest: dict[str, str] | None) -> bool:
    """True if ``out/name`` is a regular file that the marker lists with its current hash."""
    if not manifest or name not in manifest:
        return False
    return file_sha256(out / name) == manifest[name]


def _refuse_unvouched(target: Path) -> OSError:
    return _refuse(
        target,
        errno.EEXIST,
        f"was not written by mera, or has changed since (the directory's {MARKER} does not "
        "list it with this content): mera does not replace it; move it away or give a new "
        "or empty directory",
    )


def check_directory_target(out: str | Path, names=()) -> dict[str, str] | None:
    """Refuse (OSError naming ``out``) an output directory that is a symbolic link or not a
    directory, or a non-empty directory without mera's :data:`MARKER`: ``--out /`` or
    ``--out ~`` must not scatter files there. ``names``: files (relative paths) the command
    will write, known before the work: each that exists already must be vouched for by the
    marker. Returns the marker's {relative path: SHA-256} (None: no directory, or empty)."""
    out = Path(out)
    st = _unlinked_status(out, "directory")
    if st is None:
        return None
    if not stat.S_ISDIR(st.st_mode):
        raise _refuse(out, errno.ENOTDIR, "exists and is not a directory")
    try:
        entries = set(os.listdir(out))
    except OSError as err:
        raise _refuse(out, err.errno or errno.EIO, err.strerror or str(err)) from None
    if not entries:
        return None
    if MARKER not in entries:
        raise _refuse(
            out,
            errno.EEXIST,
            "is a non-empty directory that holds no earlier mera "
            f"output (no {MARKER} file): give a new or empty directory",
        )
    manifest = read_marker(out)
    for name in names:
        target = out / name
        if _unlinked_status(target, "file") is not None:
            check_file_target(target)
            if not _vouched(out, name, manifest):
                raise _refuse_unvouched(target)
    return manifest


@contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM held back while the outputs are renamed into place, and raised
    again at the end: an interrupt then leaves all of them or none. (The handlers are
    swapped rather than the signals masked: Python runs its handlers in the main thread,
    whichever thread the kernel delivers a signal to.)"""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    held = (signal.SIGINT, signal.SIGTERM)
    previous = {
        sig: signal.signal(sig, lambda signum, frame: pending.append(signum)) for sig in held
    }
    try:
        yield
    finally:
        for sig, handler in previous.items():
            # None: a handler not installed from Python, which cannot be put back
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)
        if pending:
            signal.raise_signal(pending[0])  # to the handler the command had


class OutputSet:
    """The outputs of one command, staged and then put in place together (issue 25).

    :meth:`file` and :meth:`directory` check a target (before any work) and give a
    temporary file or a scratch directory beside it to write; :meth:`commit` checks every
    target again and renames all of them into place with SIGINT/SIGTERM held back, so that
    the outputs appear together or not at all. :meth:`discard` (always called by
    :func:`output_set`) removes whatever was not committed: an interrupt or an error leaves
    no scratch file and no output of the run.
    """

    def __init__(self) -> None:
        self._files: list[tuple[Path, Path]] = []  # (target, temporary)
        self._dirs: list[tuple[Path, Path]] = []  # (target, scratch directory)

    def file(self, path: str | Path) -> Path:
        """A temporary file beside ``path`` (checked: :func:`check_file_target`) that
        :meth:`commit` renames onto it."""
        path = Path(path)
        if str(path) == STDOUT:
            raise _refuse(
                path,
                errno.EINVAL,
                "standard output ('-') is accepted only for text output: give a file name",
            )
        check_file_target(path)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}-", suffix=path.suffix, dir=path.parent)
        except OSError as err:
            raise OSError(err.errno, err.strerror, str(path)) from None
        os.close(fd)
        self._files.append((path, Path(tmp)))
        return Path(tmp)

    def directory(self, out: str | Path, names=()) -> Path:
        """A scratch directory beside ``out`` (checked: :func:`check_directory_target`,
        with the ``names`` known up front) whose files :meth:`commit` moves into it."""
        out = Path(out)
        check_directory_target(out, names)
        out.parent.mkdir(parents=True, exist_ok=True)
        scratch = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
        self._dirs.append((out, scratch))
        return scratch

    def commit(self) -> None:
        """Check every target again, then rename every output into place (signals held)."""
        moves = [self._directory_moves(out, scratch) for out, scratch in self._dirs]
        for target, _ in self._files:
            check_file_target(target)  # nothing appeared there meanwhile
        with _signals_held():
            for target, tmp in self._files:
                try:
                    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600
                    os.replace(tmp, target)
                except OSError as err:  # the user named ``target``, not our temporary
                    raise OSError(err.errno, err.strerror, str(target)) from None
            for move in moves:
                move()
        self._files = []  # renamed: nothing left to remove (the scratch directories are)

    def discard(self) -> None:
        """Remove every temporary file and scratch directory not committed."""
        for _, tmp in self._files:
            Path(tmp).unlink(missing_ok=True)
        for _, scratch in self._dirs:
            shutil.rmtree(scratch, ignore_errors=True)
        self._files, self._dirs = [], []

    @staticmethod
    def _directory_moves(out: Path, scratch: Path):
        """Check that the files of ``scratch`` may go into ``out`` (every file they replace
        vouched for by the marker, nothing in the way), write the new marker, and return
        the function that moves them."""
        manifest = check_directory_target(out)
        files = sorted(p for p in scratch.rglob("*") if p.is_file() and p.name != MARKER)
        written = {p.relative_to(scratch).as_posix(): file_sha256(p) for p in files}
        if manifest is None and not out.exists():
            (scratch / MARKER).write_text(marker_text(written), encoding="utf-8")

            def move_whole() -> None:
                os.chmod(scratch, 0o777 & ~_umask())  # mkdtemp makes 0700
                os.replace(scratch, out)

            return move_whole
        for item in sorted(scratch.rglob("*")):
            if item.is_dir():
                target = out / item.relative_to(scratch)
                if target.is_symlink() or (target.exists() and not target.is_dir()):
                    raise OSError(
                        errno.EEXIST, "is in the way of a directory (a file or a link)", str(target)
                    )
        for name in written:
            target = out / name
            if _unlinked_status(target, "file") is not None:
                check_file_target(target)
                if not _vouched(out, name, manifest):
                    raise _refuse_unvouched(target)
        # what the marker still vouches for: the earlier files this run leaves, unchanged
        kept = {
            name: digest
            for name, digest in (manifest or {}).items()
            if name not in written
            and (out / name).is_file()
            and not (out / name).is_symlink()
            and file_sha256(out / name) == digest
        }
        (scratch / MARKER).write_text(marker_text(kept | written), encoding="utf-8")

        def move_files() -> None:
            for item in sorted(scratch.rglob("*")):
                if item.is_dir():
                    (out / item.relative_to(scratch)).mkdir(parents=True, exist_ok=True)
            for name in written:
                os.replace(scratch / name, out / name)
            os.replace(scratch / MARKER, out / MARKER)  # last: it vouches for what is there

        return move_files


@contextmanager
def output_set() -> Iterator[OutputSet]:
    """An :class:`OutputSet` committed when the block succeeds and discarded in any case."""
    outputs = OutputSet()
    try:
        yield outputs
        outputs.commit()
    finally:
        outputs.discard()


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary file beside ``path`` to write; when the block succeeds it replaces
    ``path`` (with the permissions a plain ``open()`` would give), otherwise it is removed.
    No reader ever sees a half-written file. An existing ``path`` that is not a regular file
    (a link, a directory, a device) is refused before anything is written and checked again
    just before the rename (:func:`check_file_target`)."""
    with output_set() as outputs:
        tmp = outputs.file(path)
        try:
            yield tmp
        except OSError as err:  # the user named ``path``, not our temporary file
            raise OSError(err.errno, err.strerror, str(path)) from None


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write a text file so that no reader ever sees it half-written; ``-`` writes the text
    to standard output instead."""
    if str(path) == STDOUT:
        sys.stdout.write(text)
        sys.stdout.flush()
        return Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


@contextmanager
def staged_directory(out: str | Path, names=()) -> Iterator[Path]:
    """Yield a scratch directory; on success its files are moved into ``out``.

    A new ``out`` appears by one rename, complete. Into an existing ``out`` (which must be
    empty or hold mera's :data:`MARKER`: :func:`check_directory_target`) the files are moved
    only after every target has been checked (no file where a directory goes, or the
    reverse, no link, device or FIFO in the way, and every file replaced vouched for by the
    marker's SHA-256), so a failed or interrupted run leaves ``out`` as it was: no
    half-written report. The marker then lists every file mera wrote there.
    """
    with output_set() as outputs:
        yield outputs.directory(out, names)
