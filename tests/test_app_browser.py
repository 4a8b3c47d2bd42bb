"""``mera app`` in a real headless Chromium (Debian's /usr/bin/chromium, driven by Playwright).

Skipped with a reason when Chromium or Playwright is missing, unless MERA_REQUIRE_BROWSER=1
(as in CI), where that fails instead. Only loopback traffic: the server listens on 127.0.0.1
and the browser runs without any background networking. Saves a screenshot of each tab to a
temporary folder, so a test run changes no tracked file; to refresh the README's screenshots:
``MERA_SCREENSHOT_DIR=docs/screenshots python -m pytest tests/test_app_browser.py``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from test_app_support import get, running_server

CHROMIUM = Path("/usr/bin/chromium")
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
# Screenshots go to MERA_SCREENSHOT_DIR (docs/screenshots to refresh them) or, by default, to
# pytest's temporary folder of the session (made on first use, cleaned by pytest): the suite
# writes no tracked file and leaves no folder of its own behind.
SHOTS_DIR = os.environ.get("MERA_SCREENSHOT_DIR")


@pytest.fixture(scope="module")
def shots(tmp_path_factory) -> Path:
    return Path(SHOTS_DIR) if SHOTS_DIR else tmp_path_factory.mktemp("mera-shots")


REQUIRED = os.environ.get("MERA_REQUIRE_BROWSER") == "1"
WAIT = 20_000  # ms, bound on any one wait in the page


def _need(ok: bool, reason: str) -> None:
    if not ok:
        if REQUIRED:
            pytest.fail(f"{reason} (MERA_REQUIRE_BROWSER=1)")
        pytest.skip(reason)


@pytest.fixture(scope="module")
def server():
    _need(
        os.access(CHROMIUM, os.X_OK),
        f"{CHROMIUM} is missing or not executable (Debian: apt-get install chromium)",
    )
    with running_server() as s:
        yield s


@pytest.fixture(scope="module")
def browser(server):
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _need(False, "the playwright Python package is not installed (pip install -e '.[test]')")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield b
        b.close()


@pytest.fixture
def page(browser, server):
    context = browser.new_context(viewport={"width": 1500, "height": 1050}, accept_downloads=True)
    pg = context.new_page()
    pg.set_default_timeout(WAIT)
    pg.goto(server.url)
    pg.wait_for_selector("#verdict[data-verdict]")
    pg.wait_for_selector("#fig-mechanism .main-svg")
    yield pg
    context.close()


def _title(pg, graph: str) -> str:
    return pg.text_content(f"#{graph} .gtitle") or ""


def _change(pg, selector: str, value: str, watch: str) -> float:
    """Fill a control and wait until ``watch``'s text changes; the latency, s."""
    before = pg.inner_text(watch)
    start = time.perf_counter()
    pg.fill(selector, value)
    pg.wait_for_function(
        "([s, b]) => document.querySelector(s).innerText !== b", arg=[watch, before], polling=20
    )
    return time.perf_counter() - start


def test_a_change_updates_the_views_and_the_verdict(page):
    # the page opens with the design's payload, the paper's 1 kg: it locks, as every command
    # says by default
    assert page.get_attribute("#verdict", "data-verdict") == "no_equilibrium"
    assert "Locks" in page.inner_text("#verdict")
    assert "1 kg" in _title(page, "fig-torque") and "iros2019" in _title(page, "fig-torque")
    assert "1 kg" in _title(page, "fig-mechanism") and "1 kg" in _title(page, "fig-margins")
    assert "exaggerated" in _title(page, "fig-mechanism")
    latency = _change(page, "#in-payload", "0", "#verdict")
    # on its own weight the frame extends, but C1 overloads the assumed bearing (mera strength)
    assert page.get_attribute("#verdict", "data-verdict") == "overstressed"
    assert "Overstressed" in page.inner_text("#verdict")
    page.wait_for_function(
        "document.querySelector('#fig-torque .gtitle').textContent.includes('self-weight')"
    )
    assert "C1 bearing rating" in page.inner_text("#strength-readout")
    # a design value: a clearance beyond the self-weight's critical 19.5 um locks it (the
    # motors' torque would not show: at the contracted posture the overloaded bearing
    # outranks the torque, mera.analysis.verdict)
    latency2 = _change(page, "#in-clearance", "25", "#verdict")
    assert page.get_attribute("#verdict", "data-verdict") == "no_equilibrium"
    # a posture: only the mechanism view moves
    latency3 = _change(page, "#in-q1", "30", "#posture-readout")
    assert "q1 = 30.0°" in _title(page, "fig-mechanism")
    # reported, not asserted: on a shared machine a wall-clock bound only flakes (the
    # latency's numbers belong to benchmarks/run.py)
    print(
        f"\nupdate latency (incl. 0.2 s debounce): payload {latency:.2f} s, "
        f"clearance {latency2:.2f} s, posture {latency3:.2f} s"
    )


def test_invalid_values_and_a_bad_upload_are_shown_beside_their_control(page, server):
    page.fill("#in-clearance", "-3")
    page.wait_for_function(
        "document.querySelector('#err-clearance').innerText.includes('joints.clearance')"
    )
    assert "views show the last valid design" in page.inner_text("#design-stale")
    page.fill("#in-clearance", "10")
    page.wait_for_function("document.querySelector('#err-clearance').innerText === ''")
    bad = b'name = "bad"\n[scissor]\nsegments = 8\nhalf_link_length = -0.1\n'
    page.set_input_files(
        "#upload input[type=file]",
        files=[{"name": "bad.toml", "mimeType": "application/toml", "buffer": bad}],
    )
    page.wait_for_function("document.querySelector('#err-upload').innerText.length > 0")
    message = page.inner_text("#err-upload")
    assert "bad.toml" in message and "scissor.half_link_length" in message, message
    assert page.input_value("#in-half_link") == "125"  # the form keeps the valid design
    page.set_input_files(
        "#upload input[type=file]",
        files=[{"name": "junk.toml", "mimeType": "application/toml", "buffer": b"[[[ not toml"}],
    )
    page.wait_for_function("document.querySelector('#err-upload').innerText.includes('junk')")
    assert "not valid TOML" in page.inner_text("#err-upload")
    # the server still answers, and the page still works
    assert get(server.url)[0] == 200
    _change(page, "#in-payload", "0", "#verdict")  # (it opened with the design's 1 kg)
    assert page.get_attribute("#verdict", "data-verdict") == "overstressed"
    assert server.proc.poll() is None


def test_download_reads_back_as_the_same_design(page, tmp_path):
    from mera.design import resolve_design
    from mera.analysis.search import tube_section

    good = tmp_path / "start.toml"
    start = resolve_design("iros2019").with_changes(name="uploaded", joints={"clearance": 4e-6})
    good.write_text(start.to_toml())
    page.set_input_files("#upload input[type=file]", files=[str(good)])
    page.wait_for_function("document.querySelector('#in-name').value === 'uploaded'")
    assert page.input_value("#in-clearance") == "4"
    page.click("#in-section_kind")
    page.get_by_role("option", name="25x25x2", exact=True).click()
    page.wait_for_function("document.querySelector('#in-outer_width').value === '25'")
    page.fill("#in-segments", "6")
    page.fill("#in-name", "from-the-page")
    page.wait_for_function(
        "document.querySelector('#design-summary').innerText"
        ".startsWith('from-the-page: ') && document.querySelector("
        "'#design-summary').innerText.includes('6 segments')"
    )
    with page.expect_download() as info:
        page.click("#download-btn")
    path = tmp_path / "downloaded.toml"
    info.value.save_as(path)
    assert info.value.suggested_filename == "from-the-page.toml"
    expected = start.with_changes(
        name="from-the-page", scissor={"segments": 6}, section=tube_section("25x25x2")
    )
    shown = subprocess.run(
        [sys.executable, "-m", "mera", "design", "show", str(path), "--toml"],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    ).stdout
    assert shown == expected.to_toml()
    assert resolve_design(path) == expected


def test_screenshot_of_the_designer(page, shots):
    shots.mkdir(parents=True, exist_ok=True)
    page.wait_for_timeout(300)
    page.screenshot(path=str(shots / "designer.png"), full_page=True)
    assert (shots / "designer.png").stat().st_size > 10_000


def test_arm_tab_solves_plans_and_plays(page, shots):
    page.click("#tab-arm")
    page.wait_for_selector("#ik-solutions")  # the pipe scene's target, approached from above
    rows = page.locator("#ik-solutions tr").count() - 1
    assert 1 <= rows <= 5
    assert "pipe_inspection" in (page.text_content("#fig-arm .gtitle") or "")
    start = time.perf_counter()
    page.click("#plan-btn")
    page.wait_for_function(
        "document.querySelector('#play-status').innerText.includes('played')", timeout=40_000
    )
    took = time.perf_counter() - start
    status = page.inner_text("#plan-status")
    assert "collision-free motion" in status, status
    assert "no layer locks" in status, status  # the planner's lock check ran
    # the last frame's figures render after the status says "played", and plotly rebuilds a 3D
    # legend entry by entry: read title and legend in the same moment, once every entry is in
    # (bounded by WAIT)
    names = ["layer 1", "layer 2", "pipe", "tool (capsule)", "planned tool path"]
    shown = page.wait_for_function(
        """(names) => {
          const side = document.querySelector('#fig-arm .gtitle')?.textContent || '';
          const title = document.querySelector('#fig-arm-3d .gtitle')?.textContent || '';
          const legend = document.querySelector('#fig-arm-3d .legend')?.textContent || '';
          return side.includes('t = ') && names.every((n) => legend.includes(n))
            ? {title, legend} : null;
        }""",
        arg=names,
        timeout=WAIT,
    ).json_value()
    # the 3D view follows the motion too: every link of both layers, the scene, the tool path
    assert "3D view" in shown["title"] and "t = " in shown["title"], shown
    assert page.locator("#fig-arm-3d .gl-container canvas").count() >= 1
    page.wait_for_timeout(300)
    shots.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(shots / "arm.png"), full_page=True)
    print(f"\nplan and play: {took:.2f} s; {status}")
    # a typed target out of reach: the reason, next to the target
    page.fill("#in-tz", "9")
    page.wait_for_function("document.querySelector('#err-target').innerText.includes('no IK')")
    assert page.locator("#ik-solutions").count() == 0
    # a target picked on the view fills the target fields (then solved or explained)
    box = page.locator("#fig-arm .nsewdrag").first.bounding_box()
    page.mouse.click(box["x"] + box["width"] * 0.6, box["y"] + box["height"] * 0.55)
    page.wait_for_function("document.querySelector('#in-tz').value !== '9'")
    z = page.input_value("#in-tz")
    page.wait_for_function(
        "z => document.querySelector('#ik-solutions') !== null || "
        "document.querySelector('#err-target').innerText.includes(z)",
        arg=f"{float(z):.4g}",
    )


def test_arm_tab_takes_the_designers_design_as_layer_1(page):
    """With the box ticked the arm's layer 1 is the Designer tab's design: here the bare
    prototype, contracted to 170 deg when stowed. The planner then refuses to start, since that
    layer locks under what it carries (the reason of the preset's 165 deg stopper)."""
    page.click("#tab-arm")
    page.wait_for_selector("#ik-solutions")
    page.check("#in-arm-layer1 input[type=checkbox]")
    page.wait_for_function(
        "document.querySelector('#arm-layer1-note').innerText.includes('iros2019')"
    )
    page.wait_for_selector("#ik-solutions")
    page.click("#plan-btn")
    page.wait_for_function(
        "document.querySelector('#err-plan').innerText.includes('locks')", timeout=40_000
    )
    message = page.inner_text("#err-plan")
    assert "start posture locks: layer 1" in message, message
    # unticked, the arm's own layer 1 plans again
    page.uncheck("#in-arm-layer1 input[type=checkbox]")
    page.wait_for_function("document.querySelector('#arm-layer1-note').innerText === ''")


def test_a_callback_forged_in_the_page_is_refused(page, server):
    """A script in the page posts the arm tab's target callback with a server path as the
    layer-1 design (issue 12): the answer is an input error, the path is never opened."""
    import json

    from mera.design import resolve_design
    from test_app_support import callback_body

    deps = json.loads(get(server.url + "_dash-dependencies")[1])
    body = callback_body(
        deps,
        "arm-solutions",
        {
            "in-tx.value": "1",
            "in-ty.value": "0",
            "in-tz.value": "1.5",
            "in-approach.value": "any",
            "arm-layer1.data": "/etc/passwd",
        },
    )
    answer = page.evaluate(
        """async (body) => {
        const r = await fetch('/_dash-update-component', {method: 'POST',
            headers: {'Content-Type': 'application/json'}, body: JSON.stringify(body)});
        return {status: r.status, text: await r.text()};
    }""",
        body,
    )
    assert answer["status"] == 200, answer
    message = json.loads(answer["text"])["response"]["err-target"]["children"]
    assert "a path or a preset name is not accepted" in message, message
    assert "root:" not in answer["text"]
    # a forged NaN load from the page: an input error, not a verdict
    body = callback_body(
        deps,
        "fig-torque",
        {"design.data": resolve_design("iros2019").to_dict(), "load.data": [0, 0]},
    )
    text = json.dumps(body).replace('"value": [0, 0]', '"value": [NaN, 0]')
    answer = page.evaluate(
        """async (text) => {
        const r = await fetch('/_dash-update-component', {method: 'POST',
            headers: {'Content-Type': 'application/json'}, body: text});
        return {status: r.status, text: await r.text()};
    }""",
        text,
    )
    assert answer["status"] == 200, answer
    verdict = json.loads(answer["text"])["response"]["verdict"]
    assert verdict["data-verdict"] == "error" and "finite" in json.dumps(verdict)
    assert server.proc.poll() is None


# ---- issue 23: nothing cut off at 1280 px -------------------------------------------------------
FITS = """() => {
  const out = [];
  for (const plot of document.querySelectorAll('.js-plotly-plot')) {
    const box = plot.getBoundingClientRect();
    for (const t of plot.querySelectorAll('.gtitle, .legendtext, .annotation-text')) {
      const r = t.getBoundingClientRect();
      if (r.width === 0) continue;
      if (r.left < box.left - 1 || r.right > box.right + 1 || r.top < box.top - 1)
        out.push([plot.parentElement.id || plot.id, t.textContent.slice(0, 60)]);
    }
  }
  const readout = document.querySelector('#posture-readout');
  const rbox = readout.getBoundingClientRect();
  for (const s of readout.querySelectorAll('.segment')) {
    const r = s.getBoundingClientRect();
    if (r.right > rbox.right + 1 || r.bottom > rbox.bottom + 1)
      out.push(['readout', s.textContent]);
  }
  return out;
}"""


@pytest.mark.parametrize("payload", ["1", "0"])  # locked (no margins), and extending (margins)
def test_nothing_is_cut_off_at_1280_px(browser, server, payload):
    """Issue 23: at 1280 px the mechanism title ended "...self-weight o", the legend "(true
    scale, 3e-06 mm" without its bracket, and the margin table hid segments 6-7. Every title
    line, legend entry and annotation now lies inside its figure, every segment's margin inside
    the readout; and the locked design's margins figure says what locks."""
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    pg = context.new_page()
    pg.set_default_timeout(WAIT)
    try:
        pg.goto(server.url)
        pg.wait_for_selector("#verdict[data-verdict]")
        pg.wait_for_selector("#fig-mechanism .main-svg")
        if payload != "1":
            _change(pg, "#in-payload", payload, "#verdict")
            for graph in ("fig-torque", "fig-margins"):
                pg.wait_for_function(
                    f"document.querySelector('#{graph} .gtitle').textContent"
                    ".includes('self-weight')"
                )
            pg.wait_for_function(  # the posture's readout follows
                "!document.querySelector('#posture-readout').innerText.includes('—')"
            )
        assert pg.evaluate(FITS) == []
        segments = pg.locator("#posture-readout .segment")
        assert segments.count() == 8
        notes = pg.locator("#fig-margins .annotation-text")
        annotation = notes.first.text_content() if notes.count() else ""
        if payload == "1":  # it locks at the contracted posture: no bars, the reason instead
            assert "No margin to show" in annotation and "locks" in annotation
        else:
            assert annotation == ""
            assert segments.nth(7).inner_text().startswith("8: 6.")  # 6.465°, as `mera deform`
    finally:
        context.close()
