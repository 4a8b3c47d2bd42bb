"""mera: design, analysis and planning of 2-DOF scissor robot arms.

Implements and extends Teshigawara & Asada, "A Mobile Extendable Robot Arm: Singularity
Analysis and Design", IROS 2019. SI units throughout (m, N, N m, kg, Pa, rad).
"""

from .design import ScissorDesign, design_from_dict, load_design, resolve_design
from .errors import DesignError, MeraError, PostureError, ReachError


def __getattr__(name):
    """The main entry points, imported on first use (``mera.critical_clearance`` ...), so that
    ``import mera`` stays light."""
    entry = _LAZY.get(name)
    if entry is None:
        raise AttributeError(f"module 'mera' has no attribute {name!r}")
    from importlib import import_module

    return getattr(import_module(entry, __name__), name)


_LAZY = {
    "solve_statics": ".statics",
    "deform_paper": ".deformation",
    "deform_nonlinear": ".deformation.nonlinear",
    "simulate_extension": ".analysis.verdict",
    "assess": ".analysis.verdict",
    "judge": ".analysis.verdict",
    "critical_clearance": ".analysis.critical",
    "limit_payload": ".analysis.critical",
    "critical_angle": ".analysis.critical",
    "get_model": ".deformation.models",
    "torque_curve": ".analysis.extension",
    "motor_torques": ".statics",
    "forward_kinematics": ".kinematics",
    "inverse_kinematics": ".kinematics",
}

__version__ = "0.1.0"

__all__ = [
    *_LAZY,
    "DesignError",
    "MeraError",
    "PostureError",
    "ReachError",
    "ScissorDesign",
    "design_from_dict",
    "load_design",
    "resolve_design",
]
