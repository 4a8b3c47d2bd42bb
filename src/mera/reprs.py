"""Short representations of result objects: what ``print(result)`` shows.

A result holds arrays of every posture (a verdict holds its whole extension run), and the
dataclasses' default repr printed every one of them: thousands of lines for
``print(mera.judge(...))``. Each result class instead shows its name, its verdict or kind
and its key numbers, four significant digits, with arrays shown by their shape.

Examples
--------
>>> import numpy as np
>>> from mera.reprs import short_repr
>>> short_repr("Verdict", verdict="extends", peak_torque=10.5512, postures=np.zeros((25, 8)))
"Verdict(verdict='extends', peak_torque=10.55, postures=<array (25, 8)>)"
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: Arrays of at most this many values are shown in full.
SHOWN_VALUES = 4


def brief(value: Any) -> str:
    """One value, briefly: numbers to 4 significant digits, small arrays in full, larger ones
    by their shape, nested results by their own repr.

    Examples
    --------
    >>> from mera.reprs import brief
    >>> brief(0.000123456), brief([1.0, -9.80665]), brief(None), brief(np.ones((3, 2)))
    ('0.0001235', '[1, -9.807]', 'None', '<array (3, 2)>')
    """
    if value is None or isinstance(value, (bool, str)):
        return repr(value)
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return f"{float(value):.4g}"
    if isinstance(value, (list, tuple, np.ndarray)):
        a = np.asarray(value)
        if a.dtype.kind in "biuf" and a.size <= SHOWN_VALUES:
            return "[" + ", ".join(brief(v) for v in a.ravel().tolist()) + "]"
        return f"<array {tuple(a.shape)}>"
    if isinstance(value, dict):
        return (
            "{"
            + ", ".join(f"{k!r}: {brief(v)}" for k, v in list(value.items())[:6])
            + (", ..." if len(value) > 6 else "")
            + "}"
        )
    return repr(value)


def short_repr(name: str, **fields: Any) -> str:
    """``name(key=value, ...)`` with each value :func:`brief`."""
    return f"{name}(" + ", ".join(f"{k}={brief(v)}" for k, v in fields.items()) + ")"
