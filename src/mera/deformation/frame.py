"""Topology of the scissor as a planar beam frame (shared by every posture of a design).

Every link is a chain of beam elements with its own nodes; a pin joins two links' coincident
nodes in translation only. All postures of a design share this topology, so a batch of
postures is assembled and solved together. Node positions are stored as coefficients
``(alpha, beta)`` of ``X = alpha u1 + beta u2``: every point of the ideal scissor is such a
combination (docs/conventions.md), so one matrix product places the nodes of any posture.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ..design import GRAVITY, ScissorDesign
from ..kinematics import unit


@dataclass(frozen=True, eq=False)
class Scatter:
    """A 0/1 matrix (S sources -> T targets) with at most one 1 a source: it adds element and
    pin contributions into the global force vector or tangent matrix.

    :meth:`add` sums each target's sources in increasing source order, starting from 0: the
    order, so the rounding, of a sparse product ``(A.T @ values.T).T`` with A the S x T
    matrix in CSR form, which this replaces (scipy.sparse took a fifth of a second to import,
    more than most commands' arm work). The sources of each target are split into ``slots``,
    the k-th source of every target in the k-th slot: one vectorised gather and add a slot.

    Examples
    --------
    >>> import numpy as np
    >>> from mera.deformation.frame import Scatter
    >>> s = Scatter.from_pairs([0, 1, 2], [1, 0, 1], 3, 2)
    >>> s.add(np.array([[1.0, 2.0, 4.0]])).tolist()
    [[2.0, 5.0]]
    """

    n_sources: int
    n_targets: int
    source: np.ndarray  # (K,) the source of each 1
    target: np.ndarray  # (K,) its target
    slots: tuple[tuple[np.ndarray, np.ndarray], ...]  # (sources, targets) of each slot

    @classmethod
    def from_pairs(cls, source, target, n_sources: int, n_targets: int) -> Scatter:
        """The scatter of source ``source[k]`` into target ``target[k]`` (each source once)."""
        source = np.asarray(source, dtype=np.intp)
        target = np.asarray(target, dtype=np.intp)
        order = np.lexsort((source, target))  # by target, then by source
        src, dst = source[order], target[order]
        first = np.searchsorted(dst, dst)  # where each entry's target starts
        rank = np.arange(len(dst)) - first  # the entry's place among its target's sources
        slots = tuple(
            (_read_only(src[rank == k]), _read_only(dst[rank == k]))
            for k in range(int(rank.max()) + 1 if len(rank) else 0)
        )
        return cls(n_sources, n_targets, _read_only(source), _read_only(target), slots)

    def add(self, values: np.ndarray) -> np.ndarray:
        """The targets' sums, ``values`` B + (S,) -> B + (T,)."""
        values = np.asarray(values, dtype=float)
        batch = values.shape[:-1]
        # sources and targets as rows (T, B): each gather and add moves whole rows; the result
        # is the transposed view, as the sparse product's was
        rows = np.ascontiguousarray(values.reshape(-1, self.n_sources).T)
        out = np.zeros((self.n_targets, rows.shape[1]))
        for k, (src, dst) in enumerate(self.slots):  # a target at most once a slot
            if k == 0:  # 0 + x, as the sum starts (it turns -0.0 into 0.0)
                out[dst] = rows[src] + 0.0
            else:
                out[dst] += rows[src]
        return out.T.reshape(batch + (self.n_targets,))

    def restricted(self, columns) -> Scatter:
        """The scatter into the targets ``columns`` only (their order: target j of the result
        is ``columns[j]``); sources into other targets are dropped."""
        columns = np.asarray(columns, dtype=np.intp)
        where = np.full(self.n_targets, -1, dtype=np.intp)
        where[columns] = np.arange(len(columns))
        keep = where[self.target] >= 0
        return Scatter.from_pairs(
            self.source[keep], where[self.target[keep]], self.n_sources, len(columns)
        )

    def reached(self) -> np.ndarray:
        """Which targets some source adds into, (T,) bool."""
        hit = np.zeros(self.n_targets, dtype=bool)
        hit[self.target] = True
        return hit


@dataclass(frozen=True)
class Frame:
    """Nodes, elements, pins and loads of a design's frame (posture independent).

    Built by :func:`build_frame`. Arrays: ``coeffs`` (N, 2) node positions as (alpha, beta)
    of ``alpha u1 + beta u2``; ``elements`` (E, 2) node indices; ``pins`` (P, 2) node indices
    (back, forward), back = -1 for the base shaft, named by ``pin_names``; ``weights`` (N,)
    vertical self-weight and joint-part load at each node, N (down); ``tip_nodes`` the two
    tip links' nodes at C_n, which share the payload equally; ``segment_chords``
    (n, 4) the end nodes of a_k and b_k (for k = n the tip links D_{n-1}-C_n and
    E_{n-1}-C_n); ``node_link`` and ``node_s`` each node's link and its
    distance from the link's lower end, m. ``assemble_force`` and ``assemble_tangent`` are
    the 0/1 scatters (:class:`Scatter`) from element and pin contributions into the global
    vector and (flattened) matrix.

    Examples
    --------
    Node positions are posture-independent coefficients: the tip node of a posture is the
    tip of :func:`mera.kinematics.forward_kinematics`:

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.deformation.frame import build_frame
    >>> from mera.kinematics import forward_kinematics
    >>> d = resolve_design("iros2019")
    >>> f = build_frame(d)
    >>> X = f.positions(np.radians(60.0), np.radians(120.0))
    >>> bool(np.allclose(X[list(f.tip_nodes)], forward_kinematics(
    ...     d.total_length, np.radians(60.0), np.radians(120.0))))
    True
    """

    coeffs: np.ndarray  # (N, 2) node positions as (alpha, beta) of alpha u1 + beta u2
    elements: np.ndarray  # (E, 2) node indices
    pins: np.ndarray  # (P, 2) node indices (back, forward); back = -1 for the base shaft
    pin_names: tuple[str, ...]
    weights: np.ndarray  # (N,) vertical self-weight and joint-part load at each node, N (down)
    tip_nodes: tuple[int, int]  # the tip links' nodes at C_n (a_n's, b_n's): the payload's
    root_nodes: tuple[int, int]  # base links' nodes at O (rotation held by the motors)
    joint_nodes: Mapping[str, int]  # joint -> node (back link at D/E, a_k at C; the reported
    # C_k is the pin centre, :meth:`pin_centres`)
    segment_chords: np.ndarray  # (n, 4): a_k lower, a_k upper, b_k lower, b_k upper nodes
    node_link: np.ndarray  # (N,) link of each node: 0 base 1, 1 base 2, 2k a_k+1, 2k+1 b_k+1
    node_s: np.ndarray  # (N,) distance of each node from its link's lower end, m
    axial_stiffness: float
    bending_stiffness: float
    assemble_force: Scatter = field(repr=False)  # (E*6 + P*4) -> Ndof
    assemble_tangent: Scatter = field(repr=False)  # (E*36 + P*16) -> Ndof^2

    @property
    def n_nodes(self) -> int:
        """Number of nodes N."""
        return len(self.coeffs)

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom, 3N (x, y, rotation per node)."""
        return 3 * self.n_nodes

    @property
    def fixed_dofs(self) -> np.ndarray:
        """The base links' rotations at O, held by the motors."""
        return np.array([3 * self.root_nodes[0] + 2, 3 * self.root_nodes[1] + 2])

    def pin_centres(self, nodes: np.ndarray, names) -> np.ndarray:
        """The centre of each named pin: the midpoint of the two link nodes it joins.

        Within the clearance the two links' holes sit up to Ga apart; their midpoint is the
        pin centre that a mirror-symmetric frame keeps on its axis (docs/conventions.md).

        Parameters
        ----------
        nodes : numpy.ndarray, shape B + (N, 2)
            Node positions, m.
        names : sequence of str
            Pins (``pin_names``) other than O1, O2.

        Returns
        -------
        numpy.ndarray, shape B + (len(names), 2)
            m.
        """
        index = [self.pin_names.index(name) for name in names]
        back, fwd = self.pins[index, 0], self.pins[index, 1]
        return 0.5 * (nodes[..., back, :] + nodes[..., fwd, :])

    def positions(self, q1, q2) -> np.ndarray:
        """Undeformed node positions for a batch of postures.

        Parameters
        ----------
        q1, q2 : array_like, shape B
            Base-link angles, rad.

        Returns
        -------
        numpy.ndarray, shape B + (N, 2)
            Node positions, m.
        """
        u1, u2 = unit(q1)[..., None, :], unit(q2)[..., None, :]
        return self.coeffs[:, :1] * u1 + self.coeffs[:, 1:] * u2


def _read_only(a: np.ndarray) -> np.ndarray:
    """``a`` made read-only: a frame is shared by every solve of its design (and by threads)."""
    a.flags.writeable = False
    return a


def _scatter(dofs: list[np.ndarray], n_dof: int) -> tuple[Scatter, Scatter]:
    """0/1 matrices that add element vectors and matrices into the global ones."""
    vec_rows, vec_cols, mat_rows, mat_cols = [], [], [], []
    offset_v = offset_m = 0
    for d in dofs:  # d: (count, m) global dofs of each element, -1 for the ground
        count, m = d.shape
        local = offset_v + np.arange(count * m)
        flat = d.reshape(-1)
        keep = flat >= 0
        vec_rows.append(local[keep])
        vec_cols.append(flat[keep])
        rows = np.repeat(d, m, axis=1).reshape(-1)
        cols = np.tile(d, (1, m)).reshape(-1)
        local_m = offset_m + np.arange(count * m * m)
        keep = (rows >= 0) & (cols >= 0)
        mat_rows.append(local_m[keep])
        mat_cols.append(rows[keep] * n_dof + cols[keep])
        offset_v += count * m
        offset_m += count * m * m
    vr, vc = np.concatenate(vec_rows), np.concatenate(vec_cols)
    mr, mc = np.concatenate(mat_rows), np.concatenate(mat_cols)
    force = Scatter.from_pairs(vr, vc, offset_v, n_dof)
    tangent = Scatter.from_pairs(mr, mc, offset_m, n_dof * n_dof)
    return force, tangent


def build_frame(design: ScissorDesign, elements_per_half: int = 1) -> Frame:
    """The beam-and-pin frame of a design.

    One cubic (Euler-Bernoulli) element per portion is exact for loads at the joints; link
    self-weight is lumped at the element ends (half each, always vertical), whose bending
    error falls with the square of the element length.

    Parameters
    ----------
    design : ScissorDesign
        The design.
    elements_per_half : int, optional
        Beam elements per link portion (between two joints), at least 1.

    Returns
    -------
    Frame
        The topology, weights and assembly matrices.

    Raises
    ------
    ValueError
        For ``elements_per_half < 1``.

    Examples
    --------
    The prototype's frame has 2 base links and 2n links of two portions (the tip links one),
    2 + 3n pins (O1, O2, D_k, E_k, C_k), and its node weights add up to the design's
    weight:

    >>> from mera.design import GRAVITY, resolve_design
    >>> from mera.deformation.frame import build_frame
    >>> d = resolve_design("iros2019")
    >>> f = build_frame(d)
    >>> len(f.elements), len(f.pins), f.pin_names[:4]
    (32, 26, ('O1', 'O2', 'D0', 'E0'))
    >>> round(float(f.weights.sum()), 6) == round(d.total_mass * GRAVITY, 6)
    True
    """
    if elements_per_half < 1:
        raise ValueError("elements_per_half must be at least 1")
    n, m = design.n, elements_per_half
    portion = np.append(design.half_lengths, 0.0)
    c = np.concatenate([[0.0], np.cumsum(design.half_lengths)])
    w = design.mass_per_length * GRAVITY
    coeffs: list[np.ndarray] = []
    weights: list[float] = []
    node_link: list[int] = []
    node_s: list[float] = []
    n_links = [0]
    elements: list[tuple[int, int]] = []

    def link(start, direction, portions) -> list[int]:
        """Add a link's nodes and elements; return the node index at each portion boundary."""
        start, direction = np.asarray(start, float), np.asarray(direction, float)
        first = len(coeffs)
        index = n_links[0]
        n_links[0] += 1
        coeffs.append(start)
        weights.append(0.0)
        node_link.append(index)
        node_s.append(0.0)
        ends = [first]
        s = 0.0
        for length in portions:
            if length <= 0:
                continue
            for j in range(1, m + 1):
                coeffs.append(start + (s + length * j / m) * direction)
                weights.append(0.0)
                node_link.append(index)
                node_s.append(s + length * j / m)
                a, b = len(coeffs) - 2, len(coeffs) - 1
                elements.append((a, b))
                half = 0.5 * w * length / m
                weights[a] += half
                weights[b] += half
            s += length
            ends.append(len(coeffs) - 1)
        return ends

    e1, e2 = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    base1 = link((0.0, 0.0), e1, [portion[0]])
    base2 = link((0.0, 0.0), e2, [portion[0]])
    a_nodes, b_nodes = [], []
    for k in range(1, n + 1):
        a_nodes.append(
            link((c[k - 1] + portion[k - 1], c[k - 1]), e2, [portion[k - 1], portion[k]])
        )
        b_nodes.append(
            link((c[k - 1], c[k - 1] + portion[k - 1]), e1, [portion[k - 1], portion[k]])
        )

    j = design.joints
    pins, names = [(-1, base1[0]), (-1, base2[0])], ["O1", "O2"]
    joint_nodes = {"O": -1}
    chords = []
    for k in range(n):  # hinges D_k, E_k: back link's top end, forward link's bottom end
        back_D = base1[-1] if k == 0 else b_nodes[k - 1][-1]
        back_E = base2[-1] if k == 0 else a_nodes[k - 1][-1]
        pins += [(back_D, a_nodes[k][0]), (back_E, b_nodes[k][0])]
        names += [f"D{k}", f"E{k}"]
        joint_nodes[f"D{k}"], joint_nodes[f"E{k}"] = back_D, back_E
        weights[back_D] += j.mass_outer * GRAVITY
        weights[back_E] += j.mass_outer * GRAVITY
    for k in range(1, n + 1):  # crossing pins C_k (C_n: the tip pin)
        pins.append((a_nodes[k - 1][1], b_nodes[k - 1][1]))
        names.append(f"C{k}")
        joint_nodes[f"C{k}"] = a_nodes[k - 1][1]
        # The pin's part hangs on the pin, which bears in both links: its weight is shared
        # equally by the two link nodes, so a mirrored frame is loaded as the mirror image.
        part = (j.mass_center if k < n else j.mass_tip) * GRAVITY
        weights[a_nodes[k - 1][1]] += 0.5 * part
        weights[b_nodes[k - 1][1]] += 0.5 * part
        chords.append(
            (a_nodes[k - 1][0], a_nodes[k - 1][-1], b_nodes[k - 1][0], b_nodes[k - 1][-1])
        )

    coeffs_arr = np.array(coeffs)
    elements_arr = np.array(elements)
    pins_arr = np.array(pins)
    n_dof = 3 * len(coeffs_arr)
    el = elements_arr
    el_dofs = np.stack(
        [
            3 * el[:, 0],
            3 * el[:, 0] + 1,
            3 * el[:, 0] + 2,
            3 * el[:, 1],
            3 * el[:, 1] + 1,
            3 * el[:, 1] + 2,
        ],
        axis=1,
    )
    back, fwd = pins_arr[:, 0], pins_arr[:, 1]
    pin_dofs = np.stack(
        [
            np.where(back >= 0, 3 * back, -1),
            np.where(back >= 0, 3 * back + 1, -1),
            3 * fwd,
            3 * fwd + 1,
        ],
        axis=1,
    )
    force, tangent = _scatter([el_dofs, pin_dofs], n_dof)
    return Frame(
        coeffs=_read_only(coeffs_arr),
        elements=_read_only(elements_arr),
        pins=_read_only(pins_arr),
        pin_names=tuple(names),
        weights=_read_only(np.array(weights)),
        tip_nodes=(a_nodes[-1][1], b_nodes[-1][1]),
        root_nodes=(base1[0], base2[0]),
        joint_nodes=MappingProxyType(joint_nodes),
        segment_chords=_read_only(np.array(chords)),
        node_link=_read_only(np.array(node_link)),
        node_s=_read_only(np.array(node_s)),
        axial_stiffness=design.axial_stiffness,
        bending_stiffness=design.bending_stiffness,
        assemble_force=force,
        assemble_tangent=tangent,
    )
