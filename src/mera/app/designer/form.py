"""The designer's form: design <-> control values, and the errors shown next to each control.

The page shows values in the units a designer reads (mm, g, um, GPa, deg); this module is the
only place that converts them, by exact decimal shifts (``Decimal.scaleb``), so that a value
that is not edited comes back to the design bit for bit. Validation is mera's own
(:func:`mera.design.design_from_dict`); its :class:`~mera.errors.DesignError` message names the
key, which is mapped here to the control that shows it. The app adds one bound of its own: a
design has at most :data:`MAX_SEGMENTS` segments, which keeps every request under a second or
so (the CLI takes larger designs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from typing import Any

import numpy as np

from ...design import GRAVITY, ScissorDesign, design_from_dict
from ...errors import MeraError
from ...analysis.search import TUBES, tube_section

#: Largest number of segments the page evaluates (bounded work per request).
MAX_SEGMENTS = 16

CUSTOM_TUBE = "custom tube"
CUSTOM_AI = "custom A and I"
SECTION_KINDS = (*TUBES, CUSTOM_TUBE, CUSTOM_AI)


@dataclass(frozen=True)
class Field:
    """One control of the design form: its id, label, unit, TOML key and decimal shift to SI."""

    id: str
    label: str
    unit: str
    key: str  # "table.key" in the TOML layout
    shift: int  # SI value = shown value x 10**shift


FIELDS: tuple[Field, ...] = (
    Field("name", "name", "", "name", 0),
    Field("segments", "segments n", "", "scissor.segments", 0),
    Field("half_link", "half-link length l", "mm", "scissor.half_link_length", -3),
    Field("outer_width", "outer width (out of plane)", "mm", "section.outer_width", -3),
    Field("outer_height", "outer height (in plane)", "mm", "section.outer_height", -3),
    Field("inner_width", "bore width", "mm", "section.inner_width", -3),
    Field("inner_height", "bore height", "mm", "section.inner_height", -3),
    Field("area", "area A", "mm²", "section.area", -6),
    Field("second_moment", "second moment I", "mm⁴", "section.second_moment", -12),
    Field("density", "density", "kg/m³", "material.density", 0),
    Field("youngs_modulus", "Young's modulus E", "GPa", "material.youngs_modulus", 9),
    Field("mass_outer", "joint part at each D_k, E_k", "g", "joints.mass_outer", -3),
    Field("mass_center", "joint part at each C_k", "g", "joints.mass_center", -3),
    Field("mass_tip", "joint part at the tip C_n", "g", "joints.mass_tip", -3),
    Field("clearance", "joint clearance Ga", "µm", "joints.clearance", -6),
    Field("torque", "motor continuous torque (empty: none)", "N·m", "motors.continuous_torque", 0),
    Field("max_angle", "contracted base-link angle", "deg", "limits.max_base_angle_deg", 0),
    Field("min_angle", "extended base-link angle", "deg", "limits.min_base_angle_deg", 0),
)
FIELD_BY_ID = {f.id: f for f in FIELDS}
TUBE_DIMS = ("outer_width", "outer_height", "inner_width", "inner_height")
#: Table-level errors (a model validator) go to this control.
_TABLE_CONTROL = {
    "scissor": "half_link",
    "section": "section_kind",
    "material": "density",
    "joints": "clearance",
    "motors": "torque",
    "limits": "max_angle",
}
#: Every control that can show an error: the fields and the section selector.
ERROR_IDS = (*(f.id for f in FIELDS), "section_kind")


def shift(value: float, places: int) -> float:
    """``value x 10**places`` rounded once (exact decimal shift of the shortest repr)."""
    return float(Decimal(repr(float(value))).scaleb(places))


def show(value: float, places: int) -> str:
    out = shift(value, -places)
    return str(int(out)) if out.is_integer() and abs(out) < 1e15 else repr(out)


def section_kind(design: ScissorDesign) -> str:
    """The catalogue tube the design's section is, else one of the two custom kinds."""
    s = design.section
    if s.area is not None:
        return CUSTOM_AI
    dims = {k: getattr(s, k) for k in TUBE_DIMS}
    for name in TUBES:
        if all(math.isclose(dims[k], v, rel_tol=1e-12) for k, v in tube_section(name).items()):
            return name
    return CUSTOM_TUBE


def form_values(design: ScissorDesign) -> dict[str, str]:
    """{control id: shown text} for every field, and ``section_kind``."""
    data = design.to_dict()
    out: dict[str, str] = {}
    for f in FIELDS:
        table, _, key = f.key.rpartition(".")
        value = data.get(table, {}).get(key) if table else data.get(key)
        if value is None:
            out[f.id] = ""
        elif f.id == "name":
            out[f.id] = str(value)
        elif f.id == "segments":
            out[f.id] = str(int(value))
        elif isinstance(value, list):
            out[f.id] = ", ".join(show(v, f.shift) for v in value)
        else:
            out[f.id] = show(value, f.shift)
    out["section_kind"] = section_kind(design)
    return out


def _number(text: Any, f: Field) -> float:
    try:
        value = float(Decimal(str(text).strip()).scaleb(f.shift))
    except (InvalidOperation, ValueError):
        raise MeraError(f"{f.key}: {str(text).strip()!r} is not a number") from None
    if not math.isfinite(value):
        raise MeraError(f"{f.key}: must be a finite number")
    return value


def parse_field(f: Field, text: Any) -> Any:
    """The SI value of one control (``None`` for an empty optional one); MeraError if bad."""
    text = "" if text is None else str(text).strip()
    if f.id == "name":
        return text
    if f.id == "torque" and not text:
        return None
    if not text:
        raise MeraError(f"{f.key}: a value is required")
    if f.id == "segments":
        try:
            n = int(text)
        except ValueError:
            raise MeraError(f"{f.key}: {text!r} is not a whole number") from None
        if n > MAX_SEGMENTS:
            raise MeraError(
                f"{f.key}: at most {MAX_SEGMENTS} in the app (each update stays "
                "under about a second); the mera CLI takes larger designs"
            )
        return n
    if f.id == "half_link" and "," in text:
        return [_number(part, f) for part in text.split(",") if part.strip()]
    return _number(text, f)


def error_control(message: str) -> str:
    """The control that shows a design error message (``"source: key: reason"``).

    A table-level message (``section: inner_width must be smaller than outer_width``) goes to
    the first of that table's keys it mentions, else to the table's main control.
    """
    rest = message.split(": ", 1)[1] if ": " in message else message
    loc, _, reason = rest.partition(": ")
    for f in FIELDS:
        if loc == f.key or loc.startswith(f.key + "["):
            return f.id
    table = loc.split(".")[0]
    mentioned = [
        (reason.find(f.key.split(".")[1]), f.id)
        for f in FIELDS
        if f.key.startswith(table + ".") and f.key.split(".")[1] in reason
    ]
    if mentioned:
        return min(mentioned)[1]
    return _TABLE_CONTROL.get(table, "name")


def design_from_form(
    base: dict[str, Any], values: dict[str, Any]
) -> tuple[ScissorDesign | None, dict[str, str]]:
    """The design of the form (``None`` if invalid) and {control id: error message}.

    ``base`` is the loaded design's dict: keys the form does not show (the tilt limits) come
    from it. ``values`` has every field id and ``section_kind``.
    """
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
    errors: dict[str, str] = {}
    kind = values.get("section_kind") or CUSTOM_TUBE
    if kind not in SECTION_KINDS:
        errors["section_kind"] = f"section: unknown kind {kind!r}"
    skip = set()
    if kind in TUBES:
        data["section"] = tube_section(kind)
        skip = {
            "outer_width",
            "outer_height",
            "inner_width",
            "inner_height",
            "area",
            "second_moment",
        }
    elif kind == CUSTOM_TUBE:
        data["section"] = {}
        skip = {"area", "second_moment"}
    elif kind == CUSTOM_AI:  # the outer dimensions are optional there (for drawing only)
        data["section"] = {}
        skip = {"inner_width", "inner_height"}
    for f in FIELDS:
        if f.id in skip:
            continue
        if (
            kind == CUSTOM_AI
            and f.id in ("outer_width", "outer_height")
            and not str(values.get(f.id) or "").strip()
        ):
            continue
        try:
            value = parse_field(f, values.get(f.id))
        except MeraError as err:
            errors[f.id] = str(err)
            continue
        table, _, key = f.key.rpartition(".")
        target = data.setdefault(table, {}) if table else data
        if value is None:
            target.pop(key, None)
        else:
            target[key] = value
    if errors:
        return None, errors
    try:
        design = design_from_dict(data, source="design")
    except MeraError as err:
        message = str(err).removeprefix("design: ")
        return None, {error_control(str(err)): message}
    return design, {}


# ---- load and posture -----------------------------------------------------------------------
def parse_load(payload_kg: Any, direction_deg: Any) -> np.ndarray:
    """Tip load W, N, from a payload in kg and its direction in deg from +x (-90 = down)."""
    try:
        mass = float(str(payload_kg).strip() or 0)
        angle = float(str(direction_deg).strip() or -90)
    except ValueError:
        raise MeraError("load: payload (kg) and direction (deg) must be numbers") from None
    if not (math.isfinite(mass) and math.isfinite(angle)):
        raise MeraError("load: must be finite numbers")
    if not 0 <= mass <= 100:
        raise MeraError("load: payload must be between 0 and 100 kg")
    w = mass * GRAVITY
    a = math.radians(angle)
    out = np.array([w * math.cos(a), w * math.sin(a)])
    out[np.abs(out) < 1e-12 * max(w, 1.0)] = 0.0  # -90 deg is exactly (0, -W)
    return out


def parse_posture(
    design: ScissorDesign, mode: str, q1: Any, q2: Any, tilt: Any, length: Any
) -> tuple[float, float]:
    """(q1, q2), rad, from the posture controls (deg, or tilt deg and length m)."""
    from ...kinematics import angles_from_tilt_length, check_postures

    try:
        if mode == "tilt":
            t, rho = float(tilt), float(length)
        else:
            a, b = math.radians(float(q1)), math.radians(float(q2))
    except (TypeError, ValueError):
        raise MeraError("posture: the angles (deg) and length (m) must be numbers") from None
    if mode == "tilt":
        # outside the try: a MeraError is a ValueError, which would be renamed "not a number"
        if not 0 < rho < design.total_length:
            raise MeraError(f"posture: length must be between 0 and L = {design.total_length:g} m")
        a, b = angles_from_tilt_length(design.total_length, math.radians(t), rho)
    check_postures(a, b)
    return float(a), float(b)
