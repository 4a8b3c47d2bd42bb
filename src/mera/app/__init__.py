"""``mera app``: a local web page for designing a scissor and driving the MERA arm (Dash).

Tab 1, the scissor designer: the design's values, the load and a posture; the mechanism drawn
undeformed and deformed, the holding torque along the extension against the motor limit, the
segments' margins to 180 deg and the verdict. Tab 2, the arm: a side view of MERA in a scene,
a target, the ranked IK solutions and a planned motion.

Built with Dash and plotly; every number comes from mera's own functions (no physics here).
``create_app(design)`` builds the Dash app; :mod:`mera.app.server` serves it.
"""

from __future__ import annotations

from .server import create_app, make_server, serve

__all__ = ["create_app", "make_server", "serve"]
