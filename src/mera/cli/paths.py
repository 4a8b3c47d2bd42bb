"""Output paths of `mera calibrate`, `mera dynamics` and `mera design mjcf`: checked before
any work, written only once every output is produced (the figure rendered in memory first),
and then put in place together (:class:`mera.present.output.OutputSet`)."""

from __future__ import annotations

import io
import os
from pathlib import Path

from ..errors import MeraError


def check_output_path(path: Path | None, option: str, suffixes: tuple[str, ...]) -> None:
    """A user mistake (:class:`MeraError` naming the real problem) unless `path` can be
    written: the right suffix, not a directory, not a link, device or FIFO
    (:func:`mera.present.output.check_file_target`), and every existing ancestor a writable
    directory (missing ones are created when the file is written)."""
    from ..present.output import check_file_target

    if path is None:
        return
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        raise MeraError(f"{option}: {path} must end in {' or '.join(suffixes)}")
    if path.is_dir() and not path.is_symlink():
        raise MeraError(f"{option}: {path} is a directory")
    parent = path.parent
    while not parent.exists():  # the nearest ancestor that exists must be a directory
        if parent.is_symlink():
            raise MeraError(f"{option}: {parent} is a broken link")
        parent = parent.parent
    if not parent.is_dir():
        raise MeraError(f"{option}: {parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise MeraError(f"{option}: {parent} is not writable")
    try:
        check_file_target(path)  # a link, device or FIFO in the way: before the work
    except OSError as err:
        raise MeraError(f"{option}: {path} {err.strerror}") from None


def figure_bytes(fig, path: Path) -> bytes:
    """The figure rendered in the format of `path`'s suffix (as :func:`save_figure` would
    write it), and closed."""
    import matplotlib.pyplot as plt

    from ..present.plotting import savefig_options

    buf = io.BytesIO()
    try:
        fig.savefig(buf, **savefig_options(fig, Path(path).suffix[1:]))
    finally:
        plt.close(fig)
    return buf.getvalue()


def write_outputs(outputs: list[tuple[Path, str | bytes]]) -> None:
    """Write every (path, content) together: called once every content is produced; each is
    staged in a temporary file and all are renamed into place at once (an interrupt leaves
    all of them or none)."""
    from ..present.output import output_set

    with output_set() as staged:
        for path, content in outputs:
            tmp = staged.file(path)
            if isinstance(content, bytes):
                tmp.write_bytes(content)
            else:
                tmp.write_text(content, encoding="utf-8")
