"""Measurement files for calibration: one CSV row per measured posture (docs/calibration.md).

Columns (a header row names them; their order is free; lines starting with ``#`` are
comments, e.g. a file's provenance)::

    q1_deg, q2_deg    the motor readings of base links 1 and 2, deg (encoder angles: the
                      base links stand at reading + the design's zero offsets)
    load_x, load_y    the load at the tip pin C_n, N (a 1 kg payload is 0, -9.80665)
    tip_x, tip_y      the measured tip pin C_n, m, scissor frame (origin at the base shaft)
    D3_x, D3_y, ...   optional: measured joint positions (D_k, E_k, C_k), m, in x/y pairs
    sigma_m           optional: the standard deviation of every measured coordinate of the
                      row, m (camera, laser tracker); without it the noise is estimated

Every cell must be a finite number. Rows are counted from 1 (the first data row); messages
also give the file's line number.
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..design import ScissorDesign, read_text_file
from ..errors import MeraError
from ..kinematics import LIMIT_NAMES, limit_violations

REQUIRED = ("q1_deg", "q2_deg", "load_x", "load_y", "tip_x", "tip_y")
_JOINT = re.compile(r"^([DEC])(\d+)_([xy])$")


@dataclass(frozen=True)
class Measurements:
    """Measured postures, SI (angles in rad). R rows, P measured points per row.

    ``points``: the measured points' names, ``"tip"`` first, then joints (``"D3"``...);
    ``measured``: (R, P, 2) m; ``sigma``: (R,) m or None (unknown noise);
    ``q1``, ``q2``: (R,) the motor readings, rad; ``load``: (R, 2) N; ``lines``: (R,) the
    file line of each row (for messages).
    """

    q1: np.ndarray
    q2: np.ndarray
    load: np.ndarray
    points: tuple[str, ...]
    measured: np.ndarray
    sigma: np.ndarray | None
    lines: np.ndarray
    source: str = "measurements"

    def __len__(self) -> int:
        return len(self.q1)

    def subset(self, rows) -> Measurements:
        """The measurements of some rows (an index array, repeats allowed: the bootstrap)."""
        rows = np.asarray(rows)
        return Measurements(
            q1=self.q1[rows],
            q2=self.q2[rows],
            load=self.load[rows],
            points=self.points,
            measured=self.measured[rows],
            sigma=None if self.sigma is None else self.sigma[rows],
            lines=self.lines[rows],
            source=self.source,
        )

    def where(self, row: int) -> str:
        """``FILE row R (line L)`` for row index ``row`` (0-based)."""
        return f"{self.source} row {row + 1} (line {int(self.lines[row])})"


def point_positions(positions, points: tuple[str, ...]) -> np.ndarray:
    """The named points of a batch of joint positions (``JointPositions``), B + (P, 2)."""
    out = []
    for name in points:
        if name == "tip":
            out.append(positions.tip)
            continue
        family, k = name[0], int(name[1:])
        out.append(getattr(positions, family)[..., k, :])
    return np.stack(out, axis=-2)


def _joint_columns(header: list[str], design: ScissorDesign | None, source: str) -> list[str]:
    """The measured joints named by ``*_x``/``*_y`` column pairs, in header order."""
    known = set(REQUIRED) | {"sigma_m"}
    joints: list[str] = []
    axes: dict[str, set[str]] = {}
    for col in header:
        if col in known:
            continue
        m = _JOINT.match(col)
        if not m:
            raise MeraError(
                f"{source}: column {col!r} is not a measurement column (expected "
                f"{', '.join(REQUIRED)}, optional sigma_m and joint pairs like D3_x, "
                "D3_y)"
            )
        name = f"{m.group(1)}{int(m.group(2))}"
        k = int(m.group(2))
        if design is not None:
            n = design.n
            ok = (0 <= k < n) if m.group(1) in "DE" else (1 <= k <= n)
            if not ok:
                span = f"0..{n - 1}" if m.group(1) in "DE" else f"1..{n}"
                raise MeraError(
                    f"{source}: column {col!r}: the design has joints {m.group(1)}{span}"
                )
        if name not in axes:
            joints.append(name)
            axes[name] = set()
        axes[name].add(m.group(3))
    for name, have in axes.items():
        if have != {"x", "y"}:
            missing = ({"x", "y"} - have).pop()
            raise MeraError(
                f"{source}: column {name}_{missing} is missing (joint columns come in x/y pairs)"
            )
    return joints


def parse_measurements(
    text: str, design: ScissorDesign | None = None, source: str = "measurements"
) -> Measurements:
    """Read a measurement CSV (module notes). With a ``design``, joint names and the angles
    are checked against it (its joints and its limits). Raises :class:`MeraError` naming the
    row and the column of the first problem."""
    lines = text.splitlines()
    numbered = [
        (i + 1, line)
        for i, line in enumerate(lines)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not numbered:
        raise MeraError(f"{source}: no header row (the file is empty or only comments)")
    reader = csv.reader(io.StringIO("\n".join(line for _, line in numbered)))
    rows = list(reader)
    header = [c.strip() for c in rows[0]]
    if len(set(header)) != len(header):
        dup = next(c for c in header if header.count(c) > 1)
        raise MeraError(f"{source}: column {dup!r} appears twice in the header")
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise MeraError(
            f"{source}: missing column{'s' if len(missing) > 1 else ''} "
            f"{', '.join(missing)} (line {numbered[0][0]} is the header)"
        )
    joints = _joint_columns(header, design, source)
    body = rows[1:]
    if not body:
        raise MeraError(f"{source}: no measurement rows after the header")
    values = np.empty((len(body), len(header)))
    for r, row in enumerate(body):
        line = numbered[r + 1][0]
        if len(row) != len(header):
            raise MeraError(
                f"{source} row {r + 1} (line {line}): {len(row)} cells, the header "
                f"has {len(header)} columns"
            )
        for c, cell in enumerate(row):
            try:
                v = float(cell)
            except ValueError:
                raise MeraError(
                    f"{source} row {r + 1} (line {line}), column {header[c]}: "
                    f"{cell.strip()!r} is not a number"
                ) from None
            if not math.isfinite(v):
                raise MeraError(
                    f"{source} row {r + 1} (line {line}), column {header[c]}: "
                    f"{cell.strip()!r} is not finite"
                )
            values[r, c] = v
    col = {name: values[:, i] for i, name in enumerate(header)}
    line_of = np.array([numbered[r + 1][0] for r in range(len(body))])
    data = Measurements(
        q1=np.radians(col["q1_deg"]),
        q2=np.radians(col["q2_deg"]),
        load=np.stack([col["load_x"], col["load_y"]], axis=-1),
        points=("tip", *joints),
        measured=np.stack(
            [np.stack([col[f"{p}_x"], col[f"{p}_y"]], axis=-1) for p in ("tip", *joints)], axis=1
        ),
        sigma=col.get("sigma_m"),
        lines=line_of,
        source=source,
    )
    if data.sigma is not None:
        bad = np.flatnonzero(data.sigma <= 0)
        if len(bad):
            raise MeraError(f"{data.where(bad[0])}, column sigma_m: must be positive")
    check_angles(data, design)
    return data


def check_angles(data: Measurements, design: ScissorDesign | None) -> None:
    """Refuse readings that no model can take (q1 >= q2, outside 0..180 deg) and, with a
    design, postures outside its limits (after its zero offsets)."""
    for r in range(len(data)):
        q1, q2 = math.degrees(data.q1[r]), math.degrees(data.q2[r])
        if not 0 < q1 < 180:
            raise MeraError(f"{data.where(r)}, column q1_deg: {q1:g} is outside 0..180 deg")
        if not 0 < q2 < 180:
            raise MeraError(f"{data.where(r)}, column q2_deg: {q2:g} is outside 0..180 deg")
        if q1 >= q2:
            raise MeraError(
                f"{data.where(r)}, columns q1_deg, q2_deg: q1 must be smaller than "
                "q2 (base link 1 is the lower one)"
            )
    if design is None:
        return
    offsets = design.motors.zero_offsets
    flags = limit_violations(design, data.q1 + offsets[0], data.q2 + offsets[1])
    bad = np.flatnonzero(flags.any(axis=-1))
    if len(bad):
        r = int(bad[0])
        names = [n for n, f in zip(LIMIT_NAMES, flags[r], strict=True) if f]
        delta = math.degrees(data.q2[r] - data.q1[r])
        tilt = math.degrees(0.5 * (data.q1[r] + data.q2[r]))
        raise MeraError(
            f"{data.where(r)}, columns q1_deg, q2_deg: the posture (base angle "
            f"{delta:.4g} deg, tilt {tilt:.4g} deg) is outside the design's limits: "
            + "; ".join(names)
        )


def load_measurements(path: str | Path, design: ScissorDesign | None = None) -> Measurements:
    """Read a measurement CSV file (:func:`parse_measurements`)."""
    # utf-8-sig: a spreadsheet's byte order mark is not part of the first column's name
    text = read_text_file(path, "measurement").removeprefix("\ufeff")
    return parse_measurements(text, design, source=str(path))


def format_measurements(data: Measurements, comments: list[str] = ()) -> str:
    """The CSV text of ``data`` (``comments`` become ``#`` lines above the header); reading
    it back gives the same numbers (shortest round-trip decimals)."""
    header = list(REQUIRED[:4]) + [f"{p}_{a}" for p in data.points for a in "xy"]
    if data.sigma is not None:
        header.append("sigma_m")
    out = io.StringIO()
    for line in comments:
        out.write(f"# {line}\n" if line else "#\n")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    for r in range(len(data)):
        row = [
            math.degrees(data.q1[r]),
            math.degrees(data.q2[r]),
            *data.load[r],
            *data.measured[r].reshape(-1),
        ]
        if data.sigma is not None:
            row.append(data.sigma[r])
        writer.writerow([repr(float(v) + 0.0) for v in row])  # + 0.0: no "-0.0"
    return out.getvalue()
