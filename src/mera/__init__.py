"""mera: design, analysis and planning of 2-DOF scissor robot arms.

Implements and extends Teshigawara & Asada, "A Mobile Extendable Robot Arm: Singularity
Analysis and Design", IROS 2019. SI units throughout (m, N, N m, kg, Pa, rad).
"""

from .design import ScissorDesign, design_from_dict, load_design, resolve_design
from .errors import DesignError, MeraError, PostureError, ReachError

__version__ = "0.1.0"

__all__ = [
    "DesignError",
    "MeraError",
    "PostureError",
    "ReachError",
    "ScissorDesign",
    "design_from_dict",
    "load_design",
    "resolve_design",
]
