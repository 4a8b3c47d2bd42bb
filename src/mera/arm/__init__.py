"""The whole MERA arm: vehicle, rotation table and two scissor layers in series (docs/arm.md).

Modules, each importing only those before it: ``design`` (ArmDesign, TOML, preset ``mera``),
``kinematics``, ``statics``, ``geometry`` and ``scene`` (obstacles, collision), ``ik``
(redundant IK), ``planning`` (OMPL), ``trajectory``, ``urdf``, ``plotting``.
"""

from .design import ARM_PRESETS, ArmDesign, arm_from_dict, load_arm, resolve_arm
from .kinematics import JOINT_NAMES, arm_fk, planar_fk
from .statics import arm_statics

__all__ = [
    "ARM_PRESETS",
    "ArmDesign",
    "JOINT_NAMES",
    "arm_fk",
    "arm_from_dict",
    "arm_statics",
    "load_arm",
    "planar_fk",
    "resolve_arm",
]
