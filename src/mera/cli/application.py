"""The `mera` command line, assembled from one module per command group (imported by
:func:`mera.cli.main` once its signal handlers are in place: these are the heavy imports;
the list of the command modules is in :mod:`mera.cli`).

Every user mistake (bad file, impossible target, out-of-range value, bad option) prints one
`error: ...` line on stderr and exits with status 2; output files are written atomically.
A new command is a function decorated with its module's `commands.command()`; a new module is
registered in :func:`build_app` (docs/contributing.md).
"""

from __future__ import annotations

import sys
from typing import Annotated

import numpy as np
import typer

from ..errors import MeraError
from . import (
    arm,
    browser,
    calibrate,
    critical,
    design,
    design_tools,
    dynamics,
    modes,
    scissor,
    strength,
)
from .options import LOAD_HELP


def build_app() -> typer.Typer:
    """The `mera` app with every command group registered, in the order of `--help`."""
    root = typer.Typer(
        name="mera",
        help="Design, analyse and plan 2-DOF scissor robot arms (MERA, IROS 2019). "
        "The main job: `mera report` (every analysis of a design, with figures, in one "
        "folder). " + LOAD_HELP,
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
        rich_markup_mode=None,
    )
    root.callback()(_root_options)
    design_tools.commands.register(root)  # report first: the main job
    scissor.commands.register(root)
    critical.commands.register(root)
    strength.commands.register(root)
    dynamics.commands.register(root)
    modes.commands.register(root)
    calibrate.commands.register(root)
    browser.commands.register(root)
    design_app = typer.Typer(help=design.HELP, no_args_is_help=True)
    design.commands.register(design_app)
    dynamics.design_commands.register(design_app)
    root.add_typer(design_app, name="design")
    arm_app = typer.Typer(help=arm.HELP, no_args_is_help=True)
    arm.commands.register(arm_app)
    root.add_typer(arm_app, name="arm")
    return root


def _show_version(value: bool) -> None:
    if value:
        from . import version

        typer.echo(f"mera {version()}")
        raise typer.Exit()


def _root_options(
    version: Annotated[
        bool,
        typer.Option(
            "--version",
            help="Print mera's version and exit.",
            is_eager=True,
            callback=_show_version,
        ),
    ] = False,
) -> None:
    """The options of `mera` itself, before a command."""


app = build_app()


def _is_click_error(err: BaseException) -> bool:
    # Usage errors come from click, which newer typer releases vendor privately: recognise
    # them by their interface instead of importing a private module.
    return hasattr(err, "format_message") and hasattr(err, "exit_code")


def _print_design_warnings() -> None:
    """Inside `catch_warnings`: a design that stretches a model prints `warning: ...`."""
    import warnings

    from ..design.limits import DesignWarning

    warnings.simplefilter("always", DesignWarning)
    warnings.showwarning = lambda message, *args, **kwargs: typer.echo(
        f"warning: {message}", err=True
    )


def run(argv: list[str] | None) -> None:
    """Run the app on ``argv``: user mistakes become one `error:` line and exit status 2."""
    import warnings

    try:
        # Results say where a model has no answer (NaN, a verdict): numpy's floating-point
        # warnings from such postures (np.errstate) and the RuntimeWarnings numpy and scipy
        # raise for them would only add lines to stderr. Every other warning is printed, as
        # one `warning:` line.
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.filterwarnings("ignore", category=RuntimeWarning, module=r"(numpy|scipy)\b")
            _print_design_warnings()
            code = app(args=argv, standalone_mode=False, prog_name="mera")
    except MeraError as err:
        typer.echo(f"error: {err}", err=True)
        sys.exit(2)
    except OSError as err:  # an output path that cannot be written (--out FILE, --plot DIR/x)
        where = f"{err.filename}: " if err.filename else ""
        typer.echo(f"error: {where}{err.strerror or err}", err=True)
        sys.exit(2)
    except typer.Exit as err:
        sys.exit(err.exit_code)
    except MemoryError:
        typer.echo(
            "error: not enough memory for this request: ask for fewer points, draws or samples",
            err=True,
        )
        sys.exit(2)
    except typer.Abort:
        typer.echo("error: interrupted", err=True)
        sys.exit(130)
    except Exception as err:
        if not _is_click_error(err):
            raise
        if type(err).__name__ == "NoArgsIsHelpError":  # bare `mera`: show the help
            typer.echo(err.format_message())
            sys.exit(2)
        message = " ".join(err.format_message().split())
        typer.echo(f"error: {message}", err=True)
        sys.exit(2)
    sys.exit(code if isinstance(code, int) else 0)
