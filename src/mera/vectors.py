"""Planar vector helpers shared by the statics, the deformation models and the arm.

Vectors are numpy arrays whose last axis holds (x, y); any leading axes are a batch and
broadcast as numpy broadcasts. Both helpers are exact (no rounding beyond the products).

    >>> import numpy as np
    >>> from mera.vectors import cross2, perp
    >>> float(cross2(np.array([1.0, 0.0]), np.array([0.0, 2.0])))
    2.0
    >>> perp(np.array([[3.0, 4.0], [0.0, 1.0]]))
    array([[-4.,  3.],
           [-1.,  0.]])
"""

from __future__ import annotations

import numpy as np


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z-component of the cross product of planar vectors, ``a_x b_y - a_y b_x``.

    Parameters
    ----------
    a, b : array_like, shapes broadcasting to ``B + (2,)``
        Planar vectors (any unit), (x, y) on the last axis.

    Returns
    -------
    numpy.ndarray, shape ``B``
        The signed area ``a x b`` (product of the units): positive when b lies
        counter-clockwise of a. With ``a`` a lever arm (m) and ``b`` a force (N) it is the
        moment of the force about the arm's origin, N m, counter-clockwise positive.
    """
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def perp(u: np.ndarray) -> np.ndarray:
    """``u`` rotated by +90 deg: ``(-u_y, u_x)``.

    Parameters
    ----------
    u : array_like, shape ``B + (2,)``
        Planar vectors, (x, y) on the last axis.

    Returns
    -------
    numpy.ndarray, shape ``B + (2,)``
        The rotated vectors (same length, same unit); ``cross2(u, perp(u)) = |u|^2``.
    """
    return np.stack([-u[..., 1], u[..., 0]], axis=-1)
