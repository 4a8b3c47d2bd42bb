"""The page: a header, the shared stores, and the two tabs (the designer and the arm)."""

from __future__ import annotations

from dash import dcc, html

from ..design import ScissorDesign
from .designer.layout import designer_tab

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
.margins { display: flex; flex-wrap: wrap; gap: 1px 12px; margin-top: 3px; }
.margins .segment { white-space: nowrap; }
.upload { border: 1px dashed #90a4ae; border-radius: 4px; padding: 6px; text-align: center;
          cursor: pointer; font-size: 12px; }
button { font-size: 12px; padding: 4px 10px; cursor: pointer; }
.status { font-size: 11.5px; color: #2e7d32; }
.status:empty { display: none; }
"""

INDEX = (
    """<!DOCTYPE html>
<html>
<head>{%metas%}<title>{%title%}</title>{%favicon%}{%css%}<style>"""
    + CSS
    + """</style></head>
<body>{%app_entry%}<footer>{%config%}{%scripts%}{%renderer%}</footer></body>
</html>"""
)


def page(design: ScissorDesign, arm_tab) -> html.Div:
    return html.Div(
        [
            html.Div(
                className="header",
                children=[
                    html.H1("mera"),
                    html.Span(
                        "2-DOF scissor arms (Teshigawara & Asada, IROS 2019): design and "
                        "the MERA arm. All values SI unless a unit is shown."
                    ),
                ],
            ),
            dcc.Store(
                id="loaded", data={"design": design.to_dict(), "source": design.name, "nonce": 0}
            ),
            dcc.Store(id="design", data=design.to_dict()),
            # the design's payload: the default tip load of every command, the page's too
            dcc.Store(id="load", data=[float(w) for w in design.payload_force]),
            # the contracted posture the posture controls last followed (deg)
            dcc.Store(
                id="contracted",
                data=[
                    round(float(a) * 180 / 3.141592653589793, 6) for a in design.contracted_posture
                ],
            ),
            dcc.Tabs(
                id="tabs",
                value="designer",
                children=[
                    dcc.Tab(
                        label="Scissor designer",
                        value="designer",
                        id="tab-designer",
                        children=designer_tab(design),
                    ),
                    dcc.Tab(label="MERA arm", value="arm", id="tab-arm", children=arm_tab),
                ],
            ),
        ]
    )
