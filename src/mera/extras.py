"""Optional dependencies: import one where a feature needs it, or say which extra to install.

The core install (``pip install mera-arm``) holds what the scissor analysis, the report and
the other core commands import. Heavier packages are extras of ``pyproject.toml`` and are
imported only where a feature uses them, through :func:`require`, so that a missing one is a
user-facing :class:`~mera.errors.MeraError` (one ``error:`` line, exit 2) that names the extra
rather than an ``ImportError`` traceback.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from .errors import MeraError

#: The distribution name on PyPI (``[project] name`` of pyproject.toml).
DISTRIBUTION = "mera-arm"


class MissingExtra(MeraError):
    """An optional dependency of a feature is not installed."""

    def __init__(self, feature: str, extra: str):
        super().__init__(
            f"{feature} needs the optional '{extra}' dependencies: "
            f"pip install '{DISTRIBUTION}[{extra}]'"
        )
        self.feature = feature
        self.extra = extra


def require(module_name: str, extra: str, feature: str) -> ModuleType:
    """The imported module ``module_name``, or :class:`MissingExtra` naming ``extra`` (the
    pyproject extra that installs it) and ``feature`` (what the user asked for, e.g.
    ``"mera app"``)."""
    try:
        return importlib.import_module(module_name)
    except ImportError:
        raise MissingExtra(feature, extra) from None


def available(module_name: str) -> bool:
    """Whether ``module_name`` imports (for tests and optional cross-checks)."""
    try:
        importlib.import_module(module_name)
    except ImportError:
        return False
    return True
