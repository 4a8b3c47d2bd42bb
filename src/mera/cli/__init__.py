"""The `mera` command line: :func:`main`, the entry point of the ``mera`` script and of
``python -m mera``.

This module is light on purpose (the standard library and :mod:`mera.errors` only): its
:func:`main` installs the SIGINT/SIGTERM handlers first and only then imports the command
line itself (:mod:`mera.cli.application`: typer, numpy, pydantic and the command modules,
1.5-3 s on a busy machine), so that an interrupt during those imports is the same one
`error:` line and exit status (130, 143) as an interrupt during the work (issue 25).

* :mod:`~mera.cli.application`: the app, :func:`~mera.cli.application.build_app`, and the
  turning of user mistakes into one `error:` line and exit status 2;
* :mod:`~mera.cli.options`: the shared options and parsers, and :class:`~mera.cli.options.Commands`;
* :mod:`~mera.cli.scissor`: kinematics, statics, deform, torque-curve, extend, singularity, analyze;
* :mod:`~mera.cli.critical`: critical clearance, payload and angle;
* :mod:`~mera.cli.strength`: the strength of the links, pins and bearings;
* :mod:`~mera.cli.design` and :mod:`~mera.cli.design_tools`: designs, report, sweep, solutions,
  search, montecarlo;
* :mod:`~mera.cli.dynamics`, :mod:`~mera.cli.calibrate`, :mod:`~mera.cli.arm`,
  :mod:`~mera.cli.browser` (`mera app`).

A new command is a function decorated with its module's `commands.command()`; a new module is
registered in :func:`~mera.cli.application.build_app` (docs/contributing.md).
"""

from __future__ import annotations

import sys


def __getattr__(name: str):
    """``mera.cli.app`` and ``mera.cli.build_app``, imported on first use (module notes)."""
    if name in ("app", "build_app"):
        from . import application

        return getattr(application, name)
    raise AttributeError(f"module 'mera.cli' has no attribute {name!r}")


def _on_signal(signum, frame) -> None:
    """SIGINT/SIGTERM: raise :class:`~mera.errors.Interrupted` where the program is (in the
    work, or in an import), so that every `finally` (the atomic writers' scratch files) runs;
    a second signal during that cleanup is ignored."""
    import signal

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    from ..errors import Interrupted

    raise Interrupted(signum)


def _signal_handlers():
    """Install :func:`_on_signal` for SIGINT and SIGTERM (main thread only); returns the
    previous handlers, to restore."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return {}
    return {sig: signal.signal(sig, _on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}


#: The distribution whose version `mera --version` prints (pyproject.toml's ``name``).
DISTRIBUTION = "mera-arm"


def version() -> str:
    """The installed package's version (importlib.metadata), or the source tree's
    ``mera.__version__`` when mera runs from a checkout that is not installed."""
    from importlib import metadata

    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        from .. import __version__

        return __version__


#: Command groups that run with one OpenBLAS thread (:func:`_blas_threads`).
ONE_BLAS_THREAD = ("arm",)


def _blas_threads(args: list[str]) -> None:
    """One OpenBLAS thread for the commands of :data:`ONE_BLAS_THREAD`, unless the user set
    ``OPENBLAS_NUM_THREADS``; it takes effect only before numpy's first import.

    Why: the arm commands' linear algebra is small matrices in batches (a layer's frame, 90 x
    90 at most); the first few calls that OpenBLAS splits over its threads wait for them to
    wake, and on a busy 2-core machine that wait was 50-120 ms a call: the two ``eigh`` and
    ``cholesky`` calls of `mera arm plan`'s wait before a picture took 0.28 s of its 2.4-2.9 s
    (1.5-1.9 s with one thread). The sweeps and reports, with larger products, keep the
    default."""
    import os

    # (in a process that has numpy already, such as a test calling main, it would only leak
    # into the subprocesses)
    if args[:1] and args[0] in ONE_BLAS_THREAD and "numpy" not in sys.modules:
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def main(argv: list[str] | None = None) -> None:
    """Entry point: install the signal handlers, then import and run the app, turning user
    mistakes into one `error:` line, exit 2; SIGINT and SIGTERM (from the first import on)
    into `error: interrupted` / `error: terminated (SIGTERM)`, exit 130 / 143, after every
    scratch file is removed. `mera --version` answers before the app is imported."""
    import signal

    from ..errors import Interrupted

    args = sys.argv[1:] if argv is None else list(argv)
    if args == ["--version"]:
        print(f"mera {version()}")
        sys.exit(0)
    _blas_threads(args)

    previous = _signal_handlers()
    try:
        from .application import run  # the heavy imports, under the handlers

        run(argv)
    except Interrupted as err:
        name = "interrupted" if err.signum == signal.SIGINT else "terminated (SIGTERM)"
        print(f"error: {name}", file=sys.stderr, flush=True)
        sys.exit(128 + err.signum)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)
