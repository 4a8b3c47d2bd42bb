"""Immutable description of the whole MERA arm: vehicle, rotation table, two scissor layers.

MERA (Teshigawara & Asada, IROS 2019, sections I-II, Figs. 1-2) is a locomotion vehicle with a
rotation table carrying a 4-DOF extender: two 2-DOF scissor layers in series in one vertical
plane. An :class:`ArmDesign` is validated once and never changes (the Model/Data split: results
live in separate arrays). SI units everywhere; the only degree values are keys whose names end
in ``_deg``; motor speeds are in ``_rpm`` as on a motor data sheet.

Frames (see docs/arm.md):

* world: X, Y horizontal, Z up, floor at Z = 0. The vehicle pose (x, y, heading) is given by
  the scene (it is not planned).
* arm plane: the vertical plane through the table axis at azimuth ``heading + yaw``; in-plane
  coordinates (r, h) with r radial (horizontal, away from the table axis) and h up, origin at
  the layer-1 base shaft O1 (height ``table.shaft_height`` above the floor). Layer 1's
  scissor frame is this frame (docs/conventions.md's x, y), so layer-1 angles q1, q2 are absolute
  in the arm plane.
* layer-2 frame: origin O2, the layer-2 base shaft, mounted on layer 1's axis by the mount
  bracket ``mount.offset`` beyond layer 1's tip pin C_n. The bracket is held on layer 1's axis
  (see below), and layer 2's own scissor frame is fixed to it: its tilt of 90 deg (mid-range)
  points at ``mount.mid_direction_deg`` from layer 1's axis (negative: clockwise in the arm
  plane, i.e. folding over and down when layer 1 leans out). Layer-2 angles q1, q2 are
  *relative* to the bracket: they are the angles its two motors (on the bracket) read. The
  absolute direction of layer 2's axis is ``phi1 + mid_direction + (phi2 - 90 deg)``.

The mount (documented assumption; the paper does not describe it): a pin at C_n alone cannot
carry a moment, so the bracket is the carrier of a bevel-gear differential at C_n whose two
side gears are fixed to layer 1's two tip links. The carrier angle is then the mean of the two
tip links' angles, i.e. layer 1's tilt phi1 = (q1 + q2)/2 whatever the extension: layer 2's
base shaft stays on layer 1's axis. The bracket passes to layer 1 the force of everything it
carries (its own mass with layer 2's motors, layer 2, end effector and payload) through the
C_n pin, and the moment of those weights about C_n through the differential, half to each tip
link. By virtual work (d theta_bracket / dq_i = 1/2) layer 1's motors then hold
``tau_i = tau_i(tip force) - M/2`` (:mod:`mera.arm.statics`). The end effector is carried at
layer 2's tip by the same kind of differential, so it stays on layer 2's axis.

TOML layout (every key required unless marked optional)::

    name = "mera"
    [vehicle]  length, width, height (m; a box on the floor centred on the vehicle origin),
               mass (optional, kg, default 0: only the URDF's inertial uses it)
    [table]    radius, thickness (m; a disc on top of the vehicle), shaft_height (m, layer-1
               base shaft above the floor), offset_x, offset_y (optional, m, table axis in the
               vehicle frame), yaw_min_deg, yaw_max_deg, continuous_torque (N m),
               max_speed_rpm, accel_time_s (optional), mass (optional, kg, URDF only),
               inertia (optional, kg m^2), max_jerk (optional, rad/s^3: --timing jerk)
    [layer1]   design = "iros2019" (preset name, TOML path, or an inline [layer1.design] table),
               continuous_torque (optional, N m, default the design's), max_speed_rpm,
               accel_time_s (optional, s from rest to full speed), envelope_depth (optional, m)
    [layer2]   the same keys
    [mount]    offset (m, C_n of layer 1 to O2 along layer 1's axis), mass (kg: bracket and
               layer-2 motors, at O2), mid_direction_deg
    [end_effector]  offset_axial, offset_normal (m, from layer 2's tip pin, along and normal to
               layer 2's axis), mass (kg, at the tool point)
    [payload]  mass (kg, at the tool point)
    [tool]     optional: the collision body of the end effector and the payload it carries,
               from layer 2's tip pin to the tool point. shape = "capsule" (default; radius,
               default 0.02 m), "cylinder" (radius) or "box" (size = [width in the arm plane,
               depth out of it], m). The body ends at the tool point (a capsule's segment
               stops one radius short of it, so its round end touches the tool point).
    [stowed]   l1_tilt_deg, l2_tilt_deg (optional: both layers contracted at these tilts)
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..design.schema import (
    ScissorDesign,
    _format_validation_error,
    design_from_dict,
    read_toml,
    resolve_design,
    resolve_named,
)
from ..errors import DesignError
from ..design.presets import IROS2019

#: Plausible bounds of the arm's own values (docs/limits.md): a positive value (a length in
#: m, a mass in kg, a torque in N m, a speed in rpm, a time in s) is at most ARM_VALUE_MAX in
#: its unit, an offset within +-ARM_OFFSET_MAX m; 1e300 is nobody's vehicle.
ARM_VALUE_MAX = 1e5
ARM_OFFSET_MAX = 1e3
_Positive = Annotated[float, Field(gt=0, le=ARM_VALUE_MAX, allow_inf_nan=False)]
_NonNegative = Annotated[float, Field(ge=0, le=ARM_VALUE_MAX, allow_inf_nan=False)]
_Finite = Annotated[float, Field(ge=-ARM_OFFSET_MAX, le=ARM_OFFSET_MAX, allow_inf_nan=False)]


class _Table(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    @field_validator("*", mode="before")
    @classmethod
    def _int_to_float(cls, value: Any, info) -> Any:
        # TOML writes 1 and 1.0 differently; a length of 1 m is a float here.
        field = cls.model_fields.get(info.field_name)
        if isinstance(value, int) and not isinstance(value, bool) and field is not None:
            if field.annotation in (float,) or "float" in str(field.annotation):
                return float(value)
        return value


class Vehicle(_Table):
    """The vehicle, ``[vehicle]``: a box standing on the floor, the rotation table on top.

    Attributes
    ----------
    length, width, height : float
        The box, m (length along the heading).
    mass : float, default 0
        kg; only the URDF's inertial uses it.
    """

    length: _Positive
    width: _Positive
    height: _Positive
    mass: _NonNegative = 0.0  # only the URDF's inertial uses it


class Table(_Table):
    """The rotation table, ``[table]``: a disc on the vehicle turning layer 1 about a vertical
    axis (the yaw), and its motor.

    Attributes
    ----------
    radius, thickness : float
        The disc, m.
    shaft_height : float
        Height of layer 1's base shaft above the floor, m (at least the table's top).
    offset_x, offset_y : float, default 0
        The table axis in the vehicle's frame, m (x along the heading).
    mass : float, default 0
        kg; only the URDF's inertial uses it.
    yaw_min_deg, yaw_max_deg : float, default -180, 180
        The yaw's range, deg.
    continuous_torque : float, default 10
        The table motor's continuous torque, N·m.
    max_speed_rpm : float, default 10
        Its speed limit, rpm.
    accel_time_s : float, default 0.5
        Its time to full speed in the trapezoidal timing, s.
    inertia : float, default 0
        kg·m² about the table axis: the turntable and its motor's reflected rotor (the arm's
        dynamics, :mod:`mera.arm.dynamics`).
    max_jerk : float, optional
        rad/s³: the table motor's jerk limit (``mera arm plan --timing jerk``).
    """

    radius: _Positive
    thickness: _Positive
    shaft_height: _Positive
    offset_x: _Finite = 0.0
    offset_y: _Finite = 0.0
    mass: _NonNegative = 0.0  # only the URDF's inertial uses it
    yaw_min_deg: Annotated[float, Field(ge=-360, le=360, allow_inf_nan=False)] = -180.0
    yaw_max_deg: Annotated[float, Field(ge=-360, le=360, allow_inf_nan=False)] = 180.0
    continuous_torque: _Positive = 10.0
    max_speed_rpm: _Positive = 10.0
    accel_time_s: _Positive = 0.5
    # kg m^2 about the table axis: the turntable and its motor's reflected rotor (the arm's
    # dynamics, mera.arm.dynamics; default 0: the layers' inertia alone)
    inertia: _NonNegative = 0.0
    # rad/s^3: the table motor's jerk limit (`mera arm plan --timing jerk`; optional)
    max_jerk: _Positive | None = None

    @model_validator(mode="after")
    def _ordered(self) -> Table:
        if self.yaw_min_deg >= self.yaw_max_deg:
            raise ValueError("yaw_min_deg must be below yaw_max_deg")
        return self


class Layer(_Table):
    """One scissor layer: its :class:`ScissorDesign` and its two motors."""

    design: str | ScissorDesign
    continuous_torque: _Positive | None = None
    max_speed_rpm: _Positive
    accel_time_s: _Positive = 0.5
    envelope_depth: _Positive | None = None

    @field_validator("design", mode="before")
    @classmethod
    def _resolve(cls, value: Any) -> Any:
        if isinstance(value, dict):
            return design_from_dict(value, source="layer design")
        return value

    @model_validator(mode="after")
    def _has_torque(self) -> Layer:
        if self.torque_limit is None:
            raise ValueError(
                "continuous_torque is missing (neither the layer nor its design has one)"
            )
        return self

    @property
    def scissor(self) -> ScissorDesign:
        """The layer's scissor design (a preset name or file is resolved on each access)."""
        if isinstance(self.design, ScissorDesign):
            return self.design
        return resolve_design(self.design)

    @property
    def torque_limit(self) -> float | None:
        """Continuous torque of each of the layer's two motors, N m."""
        if self.continuous_torque is not None:
            return self.continuous_torque
        return self.scissor.motors.continuous_torque

    @property
    def max_speed(self) -> float:
        """Motor speed limit, rad/s."""
        return self.max_speed_rpm * 2 * math.pi / 60

    @property
    def depth(self) -> float:
        """Out-of-plane depth of the layer's envelope, m.

        Default: two tube widths (``2 * section.outer_width``), the two crossing links of a
        pair sitting side by side on their pins.
        """
        if self.envelope_depth is not None:
            return self.envelope_depth
        width = self.scissor.section.outer_width
        if width is None:
            raise DesignError("layer design has no section.outer_width: give envelope_depth")
        return 2.0 * width

    @property
    def link_depth(self) -> float:
        """In-plane depth of one link (the tube's outer_height), m."""
        h = self.scissor.section.outer_height
        if h is None:
            raise DesignError("layer design has no section.outer_height (needed for its envelope)")
        return h


class Mount(_Table):
    """How layer 2 hangs from layer 1, ``[mount]``: a boom beyond layer 1's tip pin.

    Attributes
    ----------
    offset : float
        Length of the boom beyond layer 1's tip, m.
    mass : float
        The bracket and layer 2's motors, kg (at the boom's end, O2).
    mid_direction_deg : float, default -135
        Layer 2's mid-range direction relative to layer 1's axis, deg.
    """

    offset: _NonNegative
    mass: _NonNegative
    mid_direction_deg: Annotated[float, Field(ge=-180, le=180, allow_inf_nan=False)] = -135.0


class EndEffector(_Table):
    """The tool point beyond layer 2's tip pin, ``[end_effector]``.

    Attributes
    ----------
    offset_axial, offset_normal : float, default 0
        The tool point along layer 2's axis and normal to it in the arm plane, m.
    mass : float, default 0
        The end effector's mass at the tool point, kg.
    """

    offset_axial: _Finite = 0.0
    offset_normal: _Finite = 0.0
    mass: _NonNegative = 0.0


class Payload(_Table):
    """What the tool carries, ``[payload]``.

    Attributes
    ----------
    mass : float, default 0
        kg, at the tool point (the default of ``mera arm statics --payload``).
    """

    mass: _NonNegative = 0.0


TOOL_SHAPES = ("capsule", "cylinder", "box")


class Tool(_Table):
    """The tool's collision body (module notes): a capsule, cylinder or box from layer 2's tip
    pin to the tool point."""

    shape: str = "capsule"
    radius: _Positive | None = None
    size: tuple[_Positive, _Positive] | None = None

    @field_validator("size", mode="before")
    @classmethod
    def _size_floats(cls, value: Any) -> Any:
        if isinstance(value, list):
            value = tuple(value)
        if isinstance(value, tuple):
            return tuple(
                float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in value
            )
        return value

    @model_validator(mode="after")
    def _shape_keys(self) -> Tool:
        if self.shape not in TOOL_SHAPES:
            raise ValueError(f"shape {self.shape!r}: use {', '.join(TOOL_SHAPES)}")
        if self.shape == "box":
            if self.size is None:
                raise ValueError("a box tool needs size = [width, depth] (m)")
            if self.radius is not None:
                raise ValueError("a box tool has a size, not a radius")
        elif self.size is not None:
            raise ValueError(f"a {self.shape} tool has a radius, not a size")
        return self

    @property
    def body_radius(self) -> float:
        """Radius of a capsule or cylinder (default 0.02 m); half the larger side of a box."""
        if self.shape == "box":
            return 0.5 * max(self.size)
        return 0.02 if self.radius is None else self.radius


class Stowed(_Table):
    """The stowed posture, ``[stowed]``: both layers fully contracted at these tilts (the start
    of every planned motion).

    Attributes
    ----------
    l1_tilt_deg, l2_tilt_deg : float, default 90
        Each layer's tilt φ = (q1 + q2)/2, deg, in its own frame.
    """

    l1_tilt_deg: Annotated[float, Field(gt=0, lt=180, allow_inf_nan=False)] = 90.0
    l2_tilt_deg: Annotated[float, Field(gt=0, lt=180, allow_inf_nan=False)] = 90.0


class ArmDesign(_Table):
    """A complete, validated MERA arm (immutable). See the module notes for frames and keys."""

    name: Annotated[str, Field(min_length=1)]
    vehicle: Vehicle
    table: Table
    layer1: Layer
    layer2: Layer
    mount: Mount
    end_effector: EndEffector = EndEffector()
    payload: Payload = Payload()
    tool: Tool = Tool()
    stowed: Stowed = Stowed()

    @model_validator(mode="after")
    def _table_above_vehicle(self) -> ArmDesign:
        if self.table.shaft_height < self.vehicle.height + self.table.thickness:
            raise ValueError(
                "table.shaft_height must be at or above the table top "
                "(vehicle.height + table.thickness)"
            )
        return self

    @property
    def layers(self) -> tuple[Layer, Layer]:
        return (self.layer1, self.layer2)

    @property
    def mid_direction(self) -> float:
        """Layer 2's mid-range direction relative to layer 1's axis, rad."""
        return math.radians(self.mount.mid_direction_deg)

    @property
    def stowed_joints(self) -> dict[str, float]:
        """The stowed posture: yaw 0, both layers fully contracted at their stowed tilts, rad."""
        out = {"yaw": 0.0}
        for i, (layer, tilt) in enumerate(
            zip(self.layers, (self.stowed.l1_tilt_deg, self.stowed.l2_tilt_deg), strict=True),
            start=1,
        ):
            half = math.radians(layer.scissor.limits.max_base_angle_deg) / 2
            out[f"l{i}q1"] = math.radians(tilt) - half
            out[f"l{i}q2"] = math.radians(tilt) + half
        return out

    def to_dict(self) -> dict[str, Any]:
        """A plain dict (TOML-ready) that :func:`arm_from_dict` reads back."""
        data = self.model_dump(mode="python", exclude_none=True)
        for key in ("layer1", "layer2"):
            layer = getattr(self, key)
            data[key]["design"] = (
                layer.design.to_dict() if isinstance(layer.design, ScissorDesign) else layer.design
            )
        return data

    def to_toml(self) -> str:
        import tomli_w

        return tomli_w.dumps(self.to_dict())


#: Layer 2 of the ``mera`` preset (documented choice: the paper gives no numbers for it).
#: A short, light layer for confined spaces: n = 5 segments of 70 mm half-links (L = 0.70 m:
#: 0.06 m contracted, 0.69 m extended, about a third of layer 1), a 12 x 12 mm aluminium tube
#: with a 1 mm wall (0.118 kg/m; the layer weighs 0.25 kg), 8 g joint parts at the outer
#: hinges as in the prototype, the prototype's 10 um bearing clearance and angle limits, and
#: small 4 N m servo motors (the layer needs about 1.5 N m with the 0.3 kg payload).
LAYER2_MERA: dict[str, Any] = {
    "name": "mera-layer2",
    "scissor": {"segments": 5, "half_link_length": 0.07},
    "section": {
        "outer_width": 0.012,
        "outer_height": 0.012,
        "inner_width": 0.010,
        "inner_height": 0.010,
    },
    "material": {"density": 2690.0, "youngs_modulus": 68.6e9},
    # damping_ratio assumed as the prototype's (docs/dynamics.md)
    "joints": {
        "mass_outer": 0.008,
        "mass_center": 0.0,
        "mass_tip": 0.0,
        "clearance": 10e-6,
        "damping_ratio": 0.02,
    },
    # max_jerk assumed: its full acceleration (10.5 rad/s^2) built up in 0.1 s
    "motors": {"continuous_torque": 4.0, "max_jerk": 100.0},
    "limits": {
        "max_base_angle_deg": 170.0,
        "min_base_angle_deg": 20.0,
        "min_tilt_deg": 0.0,
        "max_tilt_deg": 180.0,
    },
}

#: Layer 1 of the ``mera`` preset: the IROS 2019 prototype with a stopper at 165 deg, the
#: paper's first remedy. The prototype itself, contracted to 170 deg under what layer 1 carries
#: here (layer 2, bracket, camera and payload: 9.27 N at its tip), has no equilibrium with its
#: 10 um clearance in the nonlinear model (`mera arm statics --deformation nonlinear`, layer 1
#: margin 0): the upper segments lock. At 165 deg its deformed frame keeps 11.9 deg to the
#: singular posture; the price is 0.087 m of stroke (contracted length 0.174 -> 0.261 m).
LAYER1_MERA: dict[str, Any] = {
    **IROS2019,
    "name": "iros2019-stopper165",
    "limits": {**IROS2019["limits"], "max_base_angle_deg": 165.0},
}

#: The ``mera`` preset: the IROS 2019 prototype (with a stopper) as layer 1 on a small vehicle
#: (documented choices where the paper is silent: vehicle 0.6 x 0.5 x 0.4 m, table 0.2 m radius,
#: layer-1 shaft 0.5 m above the floor, 22 N m / 20 rpm layer-1 motors, a 0.4 kg bracket carrying
#: layer 2's motors on a 200 mm boom beyond layer 1's tip, an end effector (camera) of 0.1 kg
#: 50 mm beyond layer 2's tip and a 0.2 kg payload).
MERA: dict[str, Any] = {
    "name": "mera",
    "vehicle": {"length": 0.6, "width": 0.5, "height": 0.4},
    "table": {
        "radius": 0.2,
        "thickness": 0.05,
        "shaft_height": 0.5,
        "yaw_min_deg": -180.0,
        "yaw_max_deg": 180.0,
        "continuous_torque": 10.0,
        "max_speed_rpm": 10.0,
        "accel_time_s": 0.5,
        "max_jerk": 20.0,  # assumed: its full acceleration (2.1 rad/s^2) built up in 0.1 s
    },
    "layer1": {"design": LAYER1_MERA, "max_speed_rpm": 20.0, "accel_time_s": 0.5},
    "layer2": {"design": LAYER2_MERA, "max_speed_rpm": 30.0, "accel_time_s": 0.3},
    "mount": {"offset": 0.20, "mass": 0.4, "mid_direction_deg": -135.0},
    "end_effector": {"offset_axial": 0.05, "offset_normal": 0.0, "mass": 0.1},
    "payload": {"mass": 0.2},
    "stowed": {"l1_tilt_deg": 90.0, "l2_tilt_deg": 90.0},
}

#: Every built-in arm by name.
ARM_PRESETS: dict[str, dict[str, Any]] = {"mera": MERA}


def arm_from_dict(data: dict[str, Any], source: str = "arm", base: Path | None = None) -> ArmDesign:
    """Validate a dict with the TOML layout; raise :class:`DesignError` naming key and problem.

    A layer ``design`` that names a file is read relative to ``base`` (the TOML's folder) and
    replaced by its contents, so the arm never depends on the working directory later.
    """
    if not isinstance(data, dict):
        raise DesignError(f"{source}: expected a table of arm keys")
    data = dict(data)
    for key in ("layer1", "layer2"):
        layer = data.get(key)
        if isinstance(layer, dict) and isinstance(layer.get("design"), str):
            spec = layer["design"]
            path = Path(spec) if base is None or Path(spec).is_absolute() else base / spec
            from ..design.presets import PRESETS

            if spec not in PRESETS:
                if not path.exists():
                    raise DesignError(
                        f"{source}: {key}.design: unknown design {spec!r} "
                        f"(not a preset: {', '.join(sorted(PRESETS))}, nor a file)"
                    )
                data[key] = dict(layer, design=resolve_design(path))
    try:
        return ArmDesign.model_validate(data)
    except ValidationError as err:
        raise DesignError(_format_validation_error(err, source)) from None


def load_arm(path: str | Path) -> ArmDesign:
    """Read an arm TOML file (an arm file, or a scene file with an ``[arm]`` table)."""
    path = Path(path)
    return arm_from_dict(read_toml(path, "arm"), source=str(path), base=path.parent)


def resolve_arm(spec: str | Path | ArmDesign) -> ArmDesign:
    """A preset name, a TOML path, or an arm object -> an arm."""
    return resolve_named(spec, ArmDesign, ARM_PRESETS, arm_from_dict, load_arm, "arm", "arm preset")
