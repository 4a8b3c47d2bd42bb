"""Parsing of command-line quantities: SI unless the value carries a unit."""

from __future__ import annotations

import math
import re

from .errors import MeraError

_LENGTH = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "μm": 1e-6, "cm": 1e-2}
_FORCE = {"N": 1.0, "kN": 1e3}
_KINDS = {"length": _LENGTH, "force": _FORCE}
_PATTERN = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\d\s]*)\s*$")


def parse_quantity(text: str, kind: str, name: str) -> float:
    """``"10um"`` -> 1e-05 for kind ``length``; a bare number is SI. Raises MeraError."""
    match = _PATTERN.match(str(text))
    units = _KINDS[kind]
    if not match:
        raise MeraError(f"{name}: {text!r} is not a number (with an optional unit)")
    value, unit = float(match.group(1)), match.group(2)
    if unit and unit not in units:
        raise MeraError(f"{name}: unknown {kind} unit {unit!r} (use {', '.join(units)})")
    value *= units.get(unit, 1.0)
    if not math.isfinite(value):
        raise MeraError(f"{name}: must be finite")
    return value
