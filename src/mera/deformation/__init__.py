"""Deformation models: the paper's (eqs. 16-23) and, later, a large-deflection frame model."""

from .paper import deform_paper
from .result import DeformationResult

__all__ = ["DeformationResult", "deform_paper"]
