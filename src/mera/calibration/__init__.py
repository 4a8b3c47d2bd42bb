"""Calibration of a design from measured positions (docs/calibration.md)."""

from .fit import CalibrationResult, FittedParameter, calibrate, predict
from .measurements import Measurements, format_measurements, load_measurements, parse_measurements
from .parameters import PARAMETERS, apply_parameters, parse_fit, read_parameter

__all__ = [
    "PARAMETERS",
    "CalibrationResult",
    "FittedParameter",
    "Measurements",
    "apply_parameters",
    "calibrate",
    "format_measurements",
    "load_measurements",
    "parse_fit",
    "parse_measurements",
    "predict",
    "read_parameter",
]
