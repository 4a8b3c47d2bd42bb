"""The page: the designer tab (design, load, posture controls; the views) and the arm tab."""

from __future__ import annotations

from dash import dcc, html

from ..design import ScissorDesign
from .form import FIELD_BY_ID, SECTION_KINDS, form_values

#: Plain CSS for the page (no JavaScript of our own: Dash renders everything).
CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; margin: 0;
       color: #222; background: #fafafa; }
.header { padding: 8px 18px; background: #263238; color: #eceff1; }
.header h1 { font-size: 18px; margin: 0; display: inline-block; }
.header span { margin-left: 14px; font-size: 13px; color: #b0bec5; }
.main { display: flex; gap: 14px; padding: 10px 14px; align-items: flex-start; }
.controls { width: 330px; flex: none; background: #fff; border: 1px solid #ddd;
            border-radius: 6px; padding: 8px 12px; font-size: 13px; }
.controls h3 { font-size: 13px; margin: 12px 0 4px; color: #37474f;
               border-bottom: 1px solid #eee; padding-bottom: 2px; }
.field { display: grid; grid-template-columns: 1fr 118px; gap: 2px 6px; align-items: center;
         margin: 3px 0; }
.field label { font-size: 12px; }
.field input { width: 110px; padding: 2px 4px; font-size: 12px; }
.error { grid-column: 1 / span 2; color: #c62828; font-size: 11.5px; }
.error:empty { display: none; }
.note { color: #607d8b; font-size: 11.5px; }
.views { flex: 1; min-width: 0; }
.verdict { border-radius: 6px; padding: 10px 16px; color: #fff; margin-bottom: 10px; }
.verdict .headline { font-size: 24px; font-weight: 700; }
.verdict .detail { font-size: 14px; margin-top: 2px; }
.stale { color: #c62828; font-weight: 600; font-size: 13px; margin-bottom: 6px; }
.stale:empty { display: none; }
.grid { display: grid; grid-template-columns: minmax(320px, 1fr) minmax(380px, 1.3fr);
        gap: 10px; }
.card { background: #fff; border: 1px solid #ddd; border-radius: 6px; padding: 4px; }
.readout { font-size: 12.5px; padding: 6px 10px; overflow-x: auto; }
.readout table { border-collapse: collapse; }
.readout td, .readout th { padding: 1px 8px; text-align: right; }
.upload { border: 1px dashed #90a4ae; border-radius: 4px; padding: 6px; text-align: center;
          cursor: pointer; font-size: 12px; }
button { font-size: 12px; padding: 4px 10px; cursor: pointer; }
.status { font-size: 11.5px; color: #2e7d32; }
.status:empty { display: none; }
"""

INDEX = """<!DOCTYPE html>
<html>
<head>{%metas%}<title>{%title%}</title>{%favicon%}{%css%}<style>""" + CSS + """</style></head>
<body>{%app_entry%}<footer>{%config%}{%scripts%}{%renderer%}</footer></body>
</html>"""

DEBOUNCE = 0.2  # s without typing before a value is sent


def text_field(fid: str, value: str, label: str, unit: str = "", **kw) -> html.Div:
    caption = f"{label} ({unit})" if unit else label
    return html.Div(className="field", children=[
        html.Label(caption, htmlFor=f"in-{fid}"),
        dcc.Input(id=f"in-{fid}", type="text", value=value, debounce=DEBOUNCE, **kw),
        html.Div(id=f"err-{fid}", className="error"),
    ])


def design_field(fid: str, values: dict[str, str]) -> html.Div:
    f = FIELD_BY_ID[fid]
    return text_field(fid, values[fid], f.label, f.unit)


def designer_tab(design: ScissorDesign) -> html.Div:
    v = form_values(design)
    q1, q2 = (round(float(a) * 180 / 3.141592653589793, 6) for a in design.contracted_posture)
    controls = html.Div(className="controls", children=[
        html.H3("Design file"),
        dcc.Upload(id="upload", className="upload", max_size=256 * 1024, multiple=False,
                   children=html.Div(["Drop a design TOML here or ", html.A("choose a file")])),
        html.Div(id="upload-status", className="status"),
        html.Div(id="err-upload", className="error"),
        html.Div(style={"marginTop": "6px"}, children=[
            html.Button("Download design (TOML)", id="download-btn"),
            dcc.Download(id="download"),
        ]),
        html.Div(id="err-download", className="error"),
        html.H3("Scissor"),
        design_field("name", v),
        design_field("segments", v),
        design_field("half_link", v),
        html.Div("one length, or n lengths separated by commas", className="note"),
        html.H3("Tube section"),
        html.Div(className="field", children=[
            html.Label("catalogue tube or custom", htmlFor="in-section_kind"),
            dcc.Dropdown(id="in-section_kind", options=list(SECTION_KINDS),
                         value=v["section_kind"], clearable=False, searchable=False),
            html.Div(id="err-section_kind", className="error"),
        ]),
        design_field("outer_width", v),
        design_field("outer_height", v),
        html.Div(id="tube-fields", children=[design_field(k, v) for k in
                                             ("inner_width", "inner_height")]),
        html.Div(id="ai-fields", children=[
            design_field("area", v), design_field("second_moment", v),
            html.Div("the outer dimensions are optional here (drawing only)", className="note")]),
        html.Div(id="section-note", className="note"),
        html.H3("Material"),
        design_field("density", v),
        design_field("youngs_modulus", v),
        html.H3("Joints and motors"),
        design_field("mass_outer", v),
        design_field("mass_center", v),
        design_field("mass_tip", v),
        design_field("clearance", v),
        design_field("torque", v),
        design_field("max_angle", v),
        design_field("min_angle", v),
        html.Div(id="design-summary", className="note"),
        html.H3("Load at the tip C_n"),
        text_field("payload", "0", "payload", "kg"),
        text_field("direction", "-90", "direction from +x", "deg"),
        html.Div(id="err-load", className="error"),
        html.H3("Posture shown"),
        dcc.RadioItems(id="in-posture_mode", value="angles", inline=True,
                       options=[{"label": " q1, q2 ", "value": "angles"},
                                {"label": " tilt and length", "value": "tilt"}]),
        html.Div(id="angle-fields", children=[text_field("q1", f"{q1:g}", "q1", "deg"),
                                              text_field("q2", f"{q2:g}", "q2", "deg")]),
        html.Div(id="tilt-fields", children=[
            text_field("tilt", "90", "tilt φ", "deg"),
            text_field("length", f"{design.total_length * 0.0871557:.4g}", "length ρ", "m")]),
        html.Div(id="err-posture", className="error"),
        html.Div(children=[
            html.Label("deformation model: "),
            dcc.RadioItems(id="in-model", value="nonlinear", inline=True,
                           style={"display": "inline-block"},
                           options=[{"label": " nonlinear ", "value": "nonlinear"},
                                    {"label": " paper", "value": "paper"}]),
        ]),
        text_field("exaggeration", "", "exaggeration (empty: auto)", "×"),
    ])

    def graph(gid, h):
        return dcc.Graph(id=gid, style={"height": f"{h}px"}, config={"displaylogo": False})

    views = html.Div(className="views", children=[
        html.Div(id="design-stale", className="stale"),
        html.Div(id="verdict", className="verdict", style={"background": "#78909c"},
                 children=[html.Div("…", className="headline"),
                           html.Div("evaluating", className="detail")]),
        html.Div(className="grid", children=[
            html.Div(className="card", children=[graph("fig-mechanism", 640),
                                                 html.Div(id="posture-readout",
                                                          className="readout")]),
            html.Div(children=[
                html.Div(className="card", children=[graph("fig-torque", 400)]),
                html.Div(className="card", style={"marginTop": "10px"},
                         children=[graph("fig-margins", 340)]),
            ]),
        ]),
        html.Div(id="timing", className="note"),
    ])
    return html.Div(className="main", children=[controls, views])


def page(design: ScissorDesign, arm_tab) -> html.Div:
    return html.Div([
        html.Div(className="header", children=[
            html.H1("mera"),
            html.Span("2-DOF scissor arms (Teshigawara & Asada, IROS 2019): design and "
                      "the MERA arm. All values SI unless a unit is shown."),
        ]),
        dcc.Store(id="loaded", data={"design": design.to_dict(), "source": design.name,
                                     "nonce": 0}),
        dcc.Store(id="design", data=design.to_dict()),
        dcc.Store(id="load", data=[0.0, 0.0]),
        dcc.Tabs(id="tabs", value="designer", children=[
            dcc.Tab(label="Scissor designer", value="designer", id="tab-designer",
                    children=designer_tab(design)),
            dcc.Tab(label="MERA arm", value="arm", id="tab-arm", children=arm_tab),
        ]),
    ])
