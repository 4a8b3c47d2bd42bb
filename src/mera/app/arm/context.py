"""The arm tab's context: the scene and arm it shows, the bounds of a request's work, and
the checks of what a page sends (a target, the designer's design as layer 1)."""

from __future__ import annotations

import logging
import threading
from pathlib import Path

import numpy as np

from ...errors import MeraError
from ..guard import design_of

log = logging.getLogger("mera.app")

PLAN_TIME = 5.0  # s per planner attempt
PLAN_ATTEMPTS = 2
MAX_FRAMES = 60
#: IK solutions listed (and accepted back from the page).
SOLUTIONS = 5
#: Largest tool path a page may send back for the playback (points).
MAX_PATH = 5_000
FRAME_MS = 100  # playback interval
APPROACHES = ("down", "up", "horizontal", "any")
LAYER_COLORS = ("#1f77b4", "#ff7f0e")
PLAN_LOCK = threading.Lock()


def default_scene():
    """The pipe-inspection scene shipped in :mod:`mera.examples` (package data, so it is there
    after a plain wheel install)."""
    from ...examples import PIPE_SCENE, example

    return example(PIPE_SCENE)


def load_context(scene: str | None, strict: bool = False):
    """(scene, arm, source text) for ``--scene`` (default: the pipe-inspection example), or
    (None, None, reason) when it cannot be loaded and ``strict`` is False."""
    from importlib.resources import as_file

    from ...arm.scene import load_scene

    try:
        if scene:
            path = Path(scene)
            sc, arm = load_scene(path)
        else:
            with as_file(default_scene()) as packaged:
                sc, arm = load_scene(packaged)
            return sc, arm, f"mera's example {packaged.name}"
    except MeraError as err:
        if strict:
            raise MeraError(f"--scene: {err}") from None
        return None, None, str(err)
    except Exception as err:  # noqa: BLE001  (the arm package is optional for the designer)
        if strict:
            raise
        log.exception("arm tab")
        return None, None, f"{type(err).__name__}: {err}"
    try:
        shown = str(path.resolve().relative_to(Path.cwd()))
    except ValueError:
        shown = path.name
    return sc, arm, shown


def joint_names():
    from ...arm.kinematics import JOINT_NAMES

    return JOINT_NAMES


def stowed(arm) -> np.ndarray:
    return np.array([arm.stowed_joints[k] for k in joint_names()])


def arm_with_layer1(arm, layer1: dict | None):
    """``arm`` with its layer-1 scissor replaced by the design dict ``layer1`` (None: as it
    is); raises MeraError (DesignError) naming the problem.

    ``layer1`` comes from the page: it must be a table of design keys, validated here
    (:func:`mera.app.guard.design_of`) and handed to the arm as a design object, so that no
    string a page sends is ever taken for a preset name or a file to read."""
    if layer1 is None:
        return arm
    from ...arm.design import arm_from_dict

    design = design_of(layer1, "layer 1")
    data = arm.to_dict()
    data["layer1"] = {**data["layer1"], "design": design}
    return arm_from_dict(data, source="arm with the designer's layer 1")


def target_of(tx, ty, tz) -> np.ndarray:
    try:
        t = np.array([float(tx), float(ty), float(tz)])
    except (TypeError, ValueError):
        raise MeraError("target: X, Y and Z must be numbers (m)") from None
    if not np.all(np.isfinite(t)) or np.abs(t).max() > 50:
        raise MeraError("target: coordinates must be finite and within 50 m")
    return t
