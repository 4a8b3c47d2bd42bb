"""Example inputs shipped inside the package, so that they exist after a plain wheel install:
the pipe-inspection scene (the app's default arm scene, README's ``mera arm plan``) and the
synthetic calibration measurements (docs/calibration.md). The scripts that make figures and
data from them stay in the repository's ``examples/``.

Read them with :mod:`importlib.resources` (:func:`example`); :func:`example_path` gives a
filesystem path for a command line, in any unzipped install (a wheel, an editable install or
``src/`` on ``PYTHONPATH``).
"""

from __future__ import annotations

from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path

#: The arm scene the app opens by default.
PIPE_SCENE = "pipe_inspection.toml"
#: Synthetic measurements for ``mera calibrate``.
SYNTHETIC_MEASUREMENTS = "measurements_synthetic.csv"


def example(name: str) -> Traversable:
    """The bundled example file ``name``."""
    return files(__name__).joinpath(name)


def example_path(name: str) -> Path:
    """The bundled example ``name`` as a filesystem path."""
    return Path(str(example(name)))
