"""The designer tab's callbacks: form -> design -> views, upload and download.

Every callback catches :class:`~mera.errors.MeraError` and shows its message next to the
control it names; nothing a page sends can raise out of a callback (any other exception is
reported on the page as an internal error and logged, and the server keeps answering).
"""

from __future__ import annotations

import base64
import logging
import math
import time
import tomllib
from typing import Any

import numpy as np
from dash import Input, Output, State, html, no_update
from dash.exceptions import PreventUpdate

from ...errors import MeraError
from ...analysis.search import TUBES, tube_section
from . import compute
from ..guard import design_of, load_of
from .figures import (
    empty_figure,
    margins_figure,
    mechanism_figure,
    strength_readout,
    tornado_figure,
    torque_figure,
    verdict_words,
)
from .form import (
    CUSTOM_AI,
    ERROR_IDS,
    FIELD_BY_ID,
    FIELDS,
    TUBE_DIMS,
    design_from_form,
    form_values,
    parse_load,
    parse_posture,
    show,
)

log = logging.getLogger("mera.app")
FIELD_IDS = [f.id for f in FIELDS]
#: Largest design file the page reads, bytes (the upload control refuses larger ones first).
MAX_UPLOAD = 256 * 1024


def _internal(err: BaseException) -> str:
    log.exception("internal error in a callback")
    return f"internal error ({type(err).__name__}): {err}"


def register(app) -> None:
    """Attach the designer callbacks to a Dash app built with :func:`mera.app.page.page`."""

    # ---- upload: a design file fills the form ----------------------------------------------
    @app.callback(
        Output("loaded", "data"),
        Output("upload-status", "children"),
        Output("err-upload", "children"),
        Input("upload", "contents"),
        State("upload", "filename"),
        State("loaded", "data"),
        prevent_initial_call=True,
    )
    def on_upload(contents, filename, loaded):
        if not contents:
            raise PreventUpdate
        name = (filename if isinstance(filename, str) and filename else "uploaded file")[:200]
        try:
            if not isinstance(contents, str):
                raise MeraError(f"{name}: expected the file's contents")
            _, _, payload = contents.partition(",")
            if len(payload) > MAX_UPLOAD * 4 // 3 + 8:
                raise MeraError(f"{name}: larger than {MAX_UPLOAD // 1024} kB")
            try:
                text = base64.b64decode(payload, validate=True).decode("utf-8")
            except (ValueError, UnicodeDecodeError):
                raise MeraError(f"{name}: not a UTF-8 text file") from None
            try:
                data = tomllib.loads(text)
            except tomllib.TOMLDecodeError as err:
                raise MeraError(f"{name}: not valid TOML: {err}") from None
            design = design_of(data, source=name)
        except MeraError as err:
            return no_update, "", f"not loaded: {err}"
        except Exception as err:  # noqa: BLE001  (never crash the server)
            return no_update, "", _internal(err)
        nonce = loaded.get("nonce") if isinstance(loaded, dict) else 0
        nonce = (
            nonce
            if isinstance(nonce, int) and not isinstance(nonce, bool) and 0 <= nonce < 2**31
            else 0
        ) + 1
        return (
            {"design": design.to_dict(), "source": name, "nonce": nonce},
            f"loaded {design.name} from {name}",
            "",
        )

    # ---- the loaded design fills every control ---------------------------------------------
    @app.callback(
        *[Output(f"in-{fid}", "value", allow_duplicate=True) for fid in FIELD_IDS],
        Output("in-section_kind", "value"),
        Output("in-payload", "value"),
        Input("loaded", "data"),
        prevent_initial_call=True,
    )
    def on_loaded(loaded):
        try:
            design = design_of(loaded["design"])
        except (MeraError, KeyError, TypeError):
            raise PreventUpdate from None
        values = form_values(design)
        # the loaded design's payload becomes the page's, as it is every command's default
        payload = f"{design.payload.mass:g}"
        return (*[values[fid] for fid in FIELD_IDS], values["section_kind"], payload)

    # ---- the posture shown follows the contracted posture (a stopper moves it) -------------
    @app.callback(
        Output("in-q1", "value", allow_duplicate=True),
        Output("in-q2", "value", allow_duplicate=True),
        Output("contracted", "data"),
        Input("design", "data"),
        State("in-q1", "value"),
        State("in-q2", "value"),
        State("contracted", "data"),
        prevent_initial_call=True,
    )
    def follow_contracted(design_data, q1, q2, previous):
        """Where the posture shown is the old contracted posture, show the new one: the
        banner judges the extension from the contracted posture, so the mechanism panel shows
        that same posture (a posture the user chose elsewhere stays)."""
        if not isinstance(previous, list) or len(previous) != 2:  # a forged store
            raise PreventUpdate
        try:
            design = design_of(design_data)
            old = [float(v) for v in previous]
            shown = [float(q1), float(q2)]
        except (MeraError, TypeError, ValueError, OverflowError):
            raise PreventUpdate from None
        if not all(math.isfinite(v) for v in old + shown):
            raise PreventUpdate
        new = [round(math.degrees(a), 6) for a in design.contracted_posture]
        if new == old:
            raise PreventUpdate
        if max(abs(a - b) for a, b in zip(shown, old, strict=True)) > 1e-6:
            return no_update, no_update, new  # the user's own posture: left where it is
        return f"{new[0]:.6g}", f"{new[1]:.6g}", new

    # ---- section kind: which fields show; a catalogue tube fills its dimensions -------------
    @app.callback(
        Output("tube-fields", "style"),
        Output("ai-fields", "style"),
        *[Output(f"in-{k}", "disabled") for k in TUBE_DIMS],
        Input("in-section_kind", "value"),
    )
    def on_section_kind(kind):
        kind = kind if isinstance(kind, str) else None
        tube = {"display": "block" if kind != CUSTOM_AI else "none"}
        ai = {"display": "block" if kind == CUSTOM_AI else "none"}
        locked = kind in TUBES
        return (tube, ai, *([locked] * len(TUBE_DIMS)))

    @app.callback(
        *[Output(f"in-{k}", "value", allow_duplicate=True) for k in TUBE_DIMS],
        Input("in-section_kind", "value"),
        prevent_initial_call=True,
    )
    def fill_tube(kind):
        if not isinstance(kind, str) or kind not in TUBES:
            raise PreventUpdate
        dims = tube_section(kind)
        return tuple(show(dims[k], FIELD_BY_ID[k].shift) for k in TUBE_DIMS)

    # ---- form -> design --------------------------------------------------------------------
    @app.callback(
        Output("design", "data"),
        *[Output(f"err-{fid}", "children") for fid in ERROR_IDS],
        Output("design-stale", "children"),
        Output("design-summary", "children"),
        Output("section-note", "children"),
        *[Input(f"in-{fid}", "value") for fid in FIELD_IDS],
        Input("in-section_kind", "value"),
        State("loaded", "data"),
    )
    def on_form(*args):
        *field_values, kind, loaded = args
        kind = kind if isinstance(kind, str) else "(not a name)"
        values = dict(zip(FIELD_IDS, field_values, strict=True)) | {"section_kind": kind}
        errors: dict[str, str] = {}
        try:
            base = design_of(
                loaded["design"] if isinstance(loaded, dict) else None, "loaded design"
            )
            design, errors = design_from_form(base.to_dict(), values)
        except MeraError as err:
            design, errors = None, {"name": str(err)}
        except Exception as err:  # noqa: BLE001
            design, errors = None, {"name": _internal(err)}
        messages = [errors.get(fid, "") for fid in ERROR_IDS]
        if design is None:
            stale = "Fix the value marked in red: the views show the last valid design."
            return (no_update, *messages, stale, no_update, no_update)
        s = design.section
        note = (
            f"A = {s.cross_section_area * 1e6:.4g} mm², I = "
            f"{s.in_plane_second_moment * 1e12:.4g} mm⁴, "
            f"EI = {design.bending_stiffness:.4g} N·m²"
        )
        summary = (
            f"{design.name}: L = {design.total_length:.4g} m, "
            f"mass {design.total_mass:.3f} kg, {design.n} segments"
        )
        return (design.to_dict(), *messages, "", summary, note)

    # ---- load ------------------------------------------------------------------------------
    @app.callback(
        Output("load", "data"),
        Output("err-load", "children"),
        Input("in-payload", "value"),
        Input("in-direction", "value"),
    )
    def on_load(payload, direction):
        try:
            w = parse_load(payload, direction)
        except MeraError as err:
            return no_update, str(err)
        return [float(w[0]), float(w[1])], ""

    # ---- posture mode: show one pair, carry the posture over --------------------------------
    @app.callback(
        Output("angle-fields", "style"),
        Output("tilt-fields", "style"),
        Input("in-posture_mode", "value"),
    )
    def on_mode(mode):
        show, hide = {"display": "block"}, {"display": "none"}
        return (hide, show) if mode == "tilt" else (show, hide)

    @app.callback(
        Output("in-q1", "value"),
        Output("in-q2", "value"),
        Output("in-tilt", "value"),
        Output("in-length", "value"),
        Input("in-posture_mode", "value"),
        State("in-q1", "value"),
        State("in-q2", "value"),
        State("in-tilt", "value"),
        State("in-length", "value"),
        State("design", "data"),
        prevent_initial_call=True,
    )
    def carry_posture(mode, q1, q2, tilt, length, design_data):
        from ...kinematics import tilt_and_length

        try:
            design = design_of(design_data)
            other = "angles" if mode == "tilt" else "tilt"
            a, b = parse_posture(design, other, q1, q2, tilt, length)
        except (MeraError, TypeError):
            raise PreventUpdate from None
        phi, rho = tilt_and_length(design.total_length, a, b)
        return (
            f"{math.degrees(a):.6g}",
            f"{math.degrees(b):.6g}",
            f"{math.degrees(float(phi)):.6g}",
            f"{float(rho):.6g}",
        )

    # ---- views: verdict, torque curve, margins (design and load) ----------------------------
    @app.callback(
        Output("verdict", "children"),
        Output("verdict", "style"),
        Output("verdict", "data-verdict"),
        Output("fig-torque", "figure"),
        Output("fig-margins", "figure"),
        Output("timing", "children"),
        Input("design", "data"),
        Input("load", "data"),
    )
    def on_extension(design_data, load):
        start = time.perf_counter()
        try:
            design = design_of(design_data)
            load = load_of(load)
            with compute.budget(
                f"mera singularity -d {_design_arg(design)} --load {load[0]:g} {load[1]:g}"
            ):
                ext = compute.extension(design, load)
            verdict, headline, text, colour = verdict_words(design, ext, load)
            strength = strength_readout(ext)
            torque = torque_figure(design, ext, load)
            margins = margins_figure(design, ext, load)
        except MeraError as err:
            fig = empty_figure(str(err))
            return (
                [
                    html.Div("Not evaluated", className="headline"),
                    html.Div(str(err), className="detail"),
                ],
                {"background": "#78909c"},
                "error",
                fig,
                fig,
                "",
            )
        except Exception as err:  # noqa: BLE001
            fig = empty_figure("internal error")
            return (
                [
                    html.Div("Internal error", className="headline"),
                    html.Div(_internal(err), className="detail"),
                ],
                {"background": "#78909c"},
                "error",
                fig,
                fig,
                "",
            )
        took = time.perf_counter() - start
        return (
            [
                html.Div(headline, className="headline"),
                html.Div(text, className="detail"),
                html.Div(strength, id="strength-readout", className="detail"),
            ],
            {"background": colour},
            verdict,
            torque,
            margins,
            f"verdict: nonlinear model, {ext['points']} postures along the vertical "
            f"extension{_preview_note(ext['points'])}, evaluated in {took:.2f} s",
        )

    # ---- views: what moves the critical value (design and load) -----------------------------
    @app.callback(
        Output("fig-sensitivity", "figure"), Input("design", "data"), Input("load", "data")
    )
    def on_sensitivity(design_data, load):
        try:
            design = design_of(design_data)
            load = load_of(load)
            with compute.budget(
                f"mera critical -d {_design_arg(design)} --vary clearance "
                f"--load {load[0]:g} {load[1]:g} --sensitivity"
            ):
                found = compute.sensitivity(design, load)
            return tornado_figure(design, found, load)
        except MeraError as err:
            return empty_figure(str(err))
        except Exception as err:  # noqa: BLE001
            return empty_figure(_internal(err))

    # ---- views: the mechanism at the posture shown -----------------------------------------
    @app.callback(
        Output("fig-mechanism", "figure"),
        Output("posture-readout", "children"),
        Output("err-posture", "children"),
        Output("err-exaggeration", "children"),
        Input("design", "data"),
        Input("load", "data"),
        Input("in-posture_mode", "value"),
        Input("in-q1", "value"),
        Input("in-q2", "value"),
        Input("in-tilt", "value"),
        Input("in-length", "value"),
        Input("in-model", "value"),
        Input("in-exaggeration", "value"),
    )
    def on_posture(design_data, load, mode, q1, q2, tilt, length, model, exaggeration):
        try:
            design = design_of(design_data)
            load = load_of(load)
            try:
                a, b = parse_posture(design, mode, q1, q2, tilt, length)
            except MeraError as err:
                return no_update, no_update, str(err), ""
            factor, err_ex = None, ""
            if exaggeration not in (None, ""):
                try:
                    factor = float(exaggeration)
                    if not (math.isfinite(factor) and 0 < factor <= 1e6):
                        raise ValueError
                except (TypeError, ValueError):
                    factor, err_ex = None, "exaggeration: a number in (0, 1e6], or empty (auto)"
            d_arg, w = _design_arg(design), f"{load[0]:g} {load[1]:g}"
            started = time.monotonic()
            with compute.budget(
                f"mera deform -d {d_arg} --q1 {math.degrees(a):g} --q2 {math.degrees(b):g} "
                f"--load {w} --model {model}"
            ):
                result = compute.posture(design, a, b, load, model)
            from .figures import auto_exaggeration

            factor = factor or auto_exaggeration(design, result)
            comp, note = None, ""
            if model == "nonlinear" and not bool(np.asarray(result.closed)):
                # the frame locks at this very posture: the compensation's search around it
                # is the page's heaviest work (34 s under a 980 N side load), and it would
                # find no command that holds the tip here either
                note = "compensated IK: not tried, the frame locks at this posture"
            elif model == "nonlinear":
                from ...kinematics import forward_kinematics

                x, y = forward_kinematics(design.total_length, a, b)
                left = compute.BUDGET - (time.monotonic() - started)
                try:
                    with compute.budget(
                        f"mera kinematics -d {d_arg} --ik {float(x):.6g} {float(y):.6g} "
                        f"--compensate --load {w}",
                        seconds=max(left, 0.25),
                    ):
                        comp = compute.compensation(design, a, b, load)
                except compute.TooHeavy as err:
                    note = f"compensated IK: {err}"
            fig = mechanism_figure(design, result, load, factor, comp, note)
            readout = _readout(design, result, a, b)
        except MeraError as err:
            return empty_figure(str(err)), "", str(err), ""
        except Exception as err:  # noqa: BLE001
            return empty_figure("internal error"), "", _internal(err), ""
        return fig, readout, "", err_ex

    # ---- download --------------------------------------------------------------------------
    @app.callback(
        Output("download", "data"),
        Output("err-download", "children"),
        Input("download-btn", "n_clicks"),
        State("design", "data"),
        State("design-stale", "children"),
        prevent_initial_call=True,
    )
    def on_download(n_clicks, design_data, stale):
        if not n_clicks:
            raise PreventUpdate
        if stale:
            return no_update, "fix the values marked in red first: they are not in the design yet"
        try:
            design = design_of(design_data)
        except MeraError as err:
            return no_update, str(err)
        return {
            "content": design.to_toml(),
            "filename": _download_name(design),
            "type": "application/toml",
        }, ""


def _design_arg(design) -> str:
    """How a CLI line names the page's design: the preset's name when it is the preset,
    else the file the page's Download button writes."""
    from ...design import resolve_design
    from ...design.presets import PRESETS

    for name in PRESETS:
        if resolve_design(name).to_toml() == design.to_toml():
            return name
    return _download_name(design)


def _download_name(design) -> str:
    """The file name of the page's Download button."""
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in design.name) or "design"
    return f"{safe}.toml"


def _readout(design, result, q1: float, q2: float) -> Any:
    import numpy as np

    from ...kinematics import describe_limit_violations, tilt_and_length

    phi, rho = tilt_and_length(design.total_length, q1, q2)
    tau = np.asarray(result.motor_torque)
    rigid = np.asarray(result.rigid_motor_torque)
    margins = np.degrees(np.pi - np.asarray(result.opening_angle))
    outside = describe_limit_violations(design, q1, q2)

    def fmt(v):
        # the CLI tables' rule, so that a number reads the same on the page and in a terminal
        from ...present.output import format_cells

        return format_cells([[float(v)]])[0][0]

    # one small block a segment, wrapping onto the next line: a row of n cells was cut off
    # in a narrow card (issue 23: segments 6-7 hidden at 1280 px)
    cells = [
        html.Span(
            className="segment",
            children=[html.B(f"{k + 1}: "), fmt(m) + ("°" if np.isfinite(m) else "")],
        )
        for k, m in enumerate(margins)
    ]
    return html.Div(
        [
            html.Div(
                f"posture: q1 = {math.degrees(q1):.2f}°, q2 = {math.degrees(q2):.2f}°, "
                f"Δ = {math.degrees(q2 - q1):.2f}°, tilt φ = {math.degrees(float(phi)):.2f}°, "
                f"length ρ = {float(rho):.4f} m"
            ),
            html.Div(
                f"holding torque ({result.model}): τ1 = {fmt(tau[0])} N·m, "
                f"τ2 = {fmt(tau[1])} N·m; rigid: τ1 = {fmt(rigid[0])}, τ2 = {fmt(rigid[1])} N·m"
            ),
            html.Div(
                className="margins",
                children=[html.Span("margin to 180° of segment k (n: the tip links): "), *cells],
            ),
            html.Div(
                ("outside the design's limits: " + "; ".join(outside)) if outside else "",
                className="note",
            ),
        ]
    )


def _preview_note(points: int) -> str:
    """Whether the page's verdict is the CLI's (same resolution) or a coarser preview."""
    from ...analysis.verdict import DEFAULT_POINTS

    if points >= DEFAULT_POINTS:
        return " (as `mera singularity`)"
    return (
        f" (a preview: `mera singularity` uses {DEFAULT_POINTS} postures, and its verdict is final)"
    )
