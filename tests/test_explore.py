"""softwet explore: the engine against softwet.meso.equilibrium, refusals, the command line, and
the page in a real headless browser (Debian's Chromium driven by playwright).

The browser tests need /usr/bin/chromium (``apt-get install -y chromium``; .ci/run installs it)
and the playwright package (the test extra); without them they are skipped with the reason.
The default one moves the softness slider; the slow one (``-m slow``) every slider, the
geometry and a refusal. Both print the time from releasing a slider to the updated theta_L
in the page (the issue's target is 0.3 s; reported, not asserted: docs/explorer.md).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from softwet.cli import main
from softwet.errors import ParameterError
from softwet.explore.engine import Controls, Engine, distance

#: theta_L by the engine (warm-started, on the mesh it has adapted) against a fresh
#: softwet.meso.equilibrium (cold start on its own mesh): the discretisation's mesh dependence,
#: measured <= 1.1e-5 deg (docs/explorer.md)
MESH_TOL_DEG = 2e-5

CHROMIUM = os.environ.get("SOFTWET_CHROMIUM") or shutil.which("chromium") or (
    "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None)


@pytest.fixture(scope="module")
def engine() -> Engine:
    eng = Engine()
    eng.warm()
    return eng


def _reference(controls: Controls) -> Any:
    from softwet.meso import equilibrium

    return equilibrium(controls.params())


def test_a_warm_start_gives_the_equilibrium_of_a_cold_one(engine: Engine) -> None:
    # all four walks in one request: theta_Y0 (Newton), gamma_SV1 and lam_inf (tangent
    # predictors), then the softness (the homotopy in log ell_ec)
    target = Controls(theta_Y0=25.0, sv_over_sl=2.0, lam_inf=1.15, ell_ec=0.2)
    view = engine.solve(target)
    assert view.ok, view.message
    assert view.start.startswith("warm start from") and view.iterations > 0
    ref = _reference(target)
    assert abs(view.result.theta_L_deg - ref.theta_L_deg) <= MESH_TOL_DEG
    # r on the two meshes: 1.3e-6 apart (measured; a homotopy step remeshes at its prediction)
    assert view.result.ell_ec_over_r == pytest.approx(ref.ell_ec_over_r, rel=5e-6)
    # Young's law at the prestretch (eq:Young with eq:rheology): cos theta_Y = cos theta_Y^0
    # + (gamma_SV^1 - gamma_SL^1) g(lam_inf), g(lam) = lam - 1 - log lam
    g = 1.15 - 1 - math.log(1.15)
    cos_y = math.cos(math.radians(25.0)) + (2.0 - 1.0) / 3.0 * g
    assert view.result.theta_Y_inf_deg == pytest.approx(math.degrees(math.acos(cos_y)), abs=1e-9)
    again = engine.solve(target)  # the same sliders again: the cached state, no solve
    assert again.start == "cache" and again.iterations == 0
    assert again.result.theta_L_deg == view.result.theta_L_deg


def test_the_curve_collects_the_softness_visited(engine: Engine) -> None:
    base = Controls(theta_Y0=25.0, sv_over_sl=2.0, lam_inf=1.15)
    for ell in (0.3, 0.5):
        view = engine.solve(base.with_(ell_ec=ell))
        assert view.ok, view.message
    ells = [s for s, _ in view.curve]
    assert ells == sorted(ells) and len(ells) >= 2
    # softer is flatter (fig:transition: theta_L falls from Young's towards Neumann's angle)
    thetas = [t for _, t in view.curve]
    assert thetas == sorted(thetas, reverse=True)


def test_a_refused_parameter_is_a_message_not_an_exception(engine: Engine) -> None:
    # theta_Y^0 = 60 deg puts the dry substrate's tension below gamma_LV (meso/params.py)
    view = engine.solve(Controls(theta_Y0=60.0))
    assert not view.ok and "theta_Y0" in view.message and "Upsilon_SV - gamma_LV" in view.message
    # gamma_SV^1 - gamma_SL^1 = gamma_LV stretches the drop out of partial wetting
    view = engine.solve(Controls(geometry="axisymmetric", lam_inf=1.5, sv_over_sl=4.0))
    assert not view.ok and "lam_inf" in view.message and "partial wetting" in view.message


def test_the_sliders_ranges_are_checked() -> None:
    with pytest.raises(ParameterError, match=r"0.8 <= lam_inf <= 1.6"):
        Controls(lam_inf=2.0)
    with pytest.raises(ParameterError, match=r"ell_ec"):
        Controls(ell_ec=1e3)
    with pytest.raises(ParameterError, match=r"geometry"):
        Controls(geometry="sphere")
    assert math.isinf(distance(Controls(), Controls(geometry="axisymmetric")))
    # one decade of softness is one unit, like 10 deg of theta_Y^0
    assert distance(Controls(), Controls(ell_ec=1.0)) == pytest.approx(1.0)
    assert distance(Controls(), Controls(theta_Y0=31.06)) == pytest.approx(1.0)


def test_the_readout_carries_what_was_solved(engine: Engine) -> None:
    pytest.importorskip("panel", reason="the explorer's page needs Panel (the explore extra)")
    from softwet.explore.page import DIGITS, _readout

    view = engine.solve(Controls())
    html = _readout(view)
    assert f'data-theta-l="{view.result.theta_L_deg:.{DIGITS}f}"' in html
    assert 'data-ell-ec="0.1"' in html and 'data-geometry="plane"' in html
    refused = _readout(engine.solve(Controls(theta_Y0=60.0)))
    assert 'data-theta-l=""' in refused


def test_a_failing_solve_shows_on_the_page(engine: Engine) -> None:
    pytest.importorskip("panel", reason="the explorer's page needs Panel (the explore extra)")
    import asyncio

    from softwet.explore.page import ExplorerPage

    class Broken:
        def solve(self, controls: Controls) -> Any:
            raise RuntimeError("no luck")

    page = ExplorerPage(engine, Controls())
    page.show(engine.solve(Controls()))
    page.engine = Broken()
    asyncio.run(page._changed())
    assert page.alert.visible and "RuntimeError: no luck" in page.alert.object
    assert 'data-theta-l=""' in page.readout.object


def test_the_command_line() -> None:
    run = CliRunner().invoke(main, ["explore", "--help"])
    assert run.exit_code == 0 and "127.0.0.1" in run.output
    for option in ("--port", "--theta-y0", "--ell-ec", "--sv-over-sl", "--lam-inf", "--geometry"):
        assert option in run.output
    run = CliRunner().invoke(main, ["explore", "--port", "0"])
    assert run.exit_code == 2 and "--port" in run.output
    run = CliRunner().invoke(main, ["explore", "--lam-inf", "3"])
    assert run.exit_code == 2 and "lam_inf" in run.output and "1.6" in run.output


# -- the page in a real browser ------------------------------------------------------------------

def _playwright() -> Any:
    if CHROMIUM is None:
        pytest.skip("no Chromium: the browser test needs Debian's chromium (apt-get install -y "
                    "chromium, as .ci/run does) or SOFTWET_CHROMIUM=/path/to/chromium")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("the browser test needs the playwright package (pip install '.[test]')")
    pytest.importorskip("panel", reason="the explorer's page needs Panel (the explore extra)")
    return sync_playwright


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server() -> Iterator[str]:
    """``softwet explore`` on a free port of 127.0.0.1, as a user starts it."""
    _playwright()
    port = _free_port()
    log = open(Path(os.environ.get("TMPDIR", "/tmp")) / f"softwet-explore-{port}.log", "w+")  # noqa: SIM115
    proc = subprocess.Popen([sys.executable, "-m", "softwet.cli", "explore", "--port", str(port)],
                            stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}/"
    deadline = time.monotonic() + 180
    try:
        while True:
            if proc.poll() is not None:
                log.seek(0)
                pytest.fail(f"softwet explore exited with {proc.returncode}:\n{log.read()}")
            try:
                with urllib.request.urlopen(url, timeout=30) as r:
                    if r.status == 200:
                        break
            except OSError:
                pass
            if time.monotonic() > deadline:
                pytest.fail("softwet explore did not answer within 180 s")
            time.sleep(0.5)
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log.close()


#: records when the pointer is released and when the readout next shows other parameters or
#: another theta_L (a MutationObserver in the readout's shadow root: the page's own clock)
_WATCH = """el => {
  const root = el.getRootNode();
  const key = e => e.getAttribute('data-theta-l') + '|' + e.getAttribute('data-ell-ec') + '|' +
      e.getAttribute('data-theta-y0') + '|' + e.getAttribute('data-sv-over-sl') + '|' +
      e.getAttribute('data-lam-inf') + '|' + e.getAttribute('data-geometry');
  const old = key(el);
  window.__sw = {released: null, changed: null};
  window.addEventListener('pointerup', () => { window.__sw.released ??= performance.now(); },
                          {capture: true, once: true});
  const obs = new MutationObserver(() => {
    const now = root.querySelector('#sw-readout');
    if (now && key(now) !== old) { window.__sw.changed = performance.now(); obs.disconnect(); }
  });
  obs.observe(root, {subtree: true, childList: true, characterData: true, attributes: true});
}"""

#: counts the stylesheets the server sends after loading: a pane's update that carries them
#: makes the browser restyle and lay out the whole page (docs/explorer.md, "Response time")
_SHEETS = """() => {
  window.__sw_sheets = [];
  for (const doc of Bokeh.documents)
    doc.on_change(e => { if (e.attr === 'stylesheets') window.__sw_sheets.push(e.model.type); });
}"""

#: the sliders in page order (app.ExplorerPage.layout)
_SLIDERS = ("theta_Y0", "ell_ec", "sv_over_sl", "lam_inf")


def _attrs(readout: Any) -> dict[str, str]:
    keys = ("theta-y0", "ell-ec", "sv-over-sl", "lam-inf", "geometry", "theta-l")
    return {k: readout.get_attribute(f"data-{k}") for k in keys}


def _controls(a: dict[str, str]) -> Controls:
    return Controls(theta_Y0=float(a["theta-y0"]), ell_ec=float(a["ell-ec"]),
                    sv_over_sl=float(a["sv-over-sl"]), lam_inf=float(a["lam-inf"]),
                    geometry=a["geometry"])


def _drag(page: Any, readout: Any, slider: str, dx: float) -> tuple[dict[str, str], float]:
    """Drag a slider's handle by dx pixels as a user does; (new readout, release -> update in
    ms by the page's clock)."""
    readout.evaluate(_WATCH)
    handle = page.locator(".noUi-handle").nth(_SLIDERS.index(slider))
    box = handle.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + dx, y, steps=4)
    page.mouse.up()
    return _updated(page, readout)


def _updated(page: Any, readout: Any) -> tuple[dict[str, str], float]:
    page.wait_for_function("() => window.__sw.changed !== null", timeout=120_000)
    sw = page.evaluate("window.__sw")
    return _attrs(readout), sw["changed"] - sw["released"]


def _check_theta(shown: dict[str, str]) -> float:
    """The shown theta_L against softwet.meso.equilibrium for the shown parameters, to the
    shown digits (half a unit of the last one, plus the mesh dependence); the difference."""
    from softwet.explore.page import DIGITS

    ref = _reference(_controls(shown)).theta_L_deg
    digits = len(shown["theta-l"].split(".")[1])
    assert digits == DIGITS
    assert abs(float(shown["theta-l"]) - ref) <= 0.5 * 10.0**-DIGITS + MESH_TOL_DEG, (shown, ref)
    return float(shown["theta-l"]) - ref


def _report(record_property: Any, name: str, times: list[tuple[str, float]]) -> None:
    text = ", ".join(f"{what} {ms:.0f} ms" for what, ms in times)
    print(f"\nexplorer, slider release -> updated theta_L in the browser: {text}")
    record_property(name, json.dumps(times))


def _open(p: Any, url: str) -> tuple[Any, Any, Any]:
    browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
    page = browser.new_page(viewport={"width": 1400, "height": 960})
    page.goto(url, timeout=120_000)
    readout = page.locator("#sw-readout")
    readout.wait_for(timeout=120_000)
    return browser, page, readout


def test_the_page_answers_the_softness_slider(server: str, tmp_path: Path,
                                              record_property: Any) -> None:
    sync_playwright = _playwright()
    with sync_playwright() as p:
        browser, page, readout = _open(p, server)
        start = _attrs(readout)
        assert _controls(start) == Controls()
        page.evaluate(_SHEETS)
        # the first move after loading, reported on its own: it used to wait for the browser
        # to restyle the whole page (Panel's stylesheets sent again, docs/explorer.md)
        first, ms_first = _drag(page, readout, "ell_ec", 8)
        times = [("first move", ms_first)]
        shown = [first]
        for dx in (8, -16):  # a new softness, then back to a state solved before
            a, ms = _drag(page, readout, "ell_ec", dx)
            shown.append(a)
            times.append(("cached" if a in shown[:-1] else "new state", ms))
        sheets = page.evaluate("window.__sw_sheets")
        page.screenshot(path=str(tmp_path / "explorer.png"))
        if os.environ.get("SOFTWET_EXPLORER_SCREENSHOT"):
            page.screenshot(path=os.environ["SOFTWET_EXPLORER_SCREENSHOT"])
        browser.close()
    _report(record_property, "explorer_response_ms", times)
    ells = [float(a["ell-ec"]) for a in (start, *shown)]
    assert ells[1] > ells[0] and ells[2] > ells[1]  # the handle moved right, twice
    for a in shown:  # only the softness moved
        assert {k: v for k, v in a.items() if k not in ("ell-ec", "theta-l")} == {
            k: v for k, v in start.items() if k not in ("ell-ec", "theta-l")}
    for a in shown[:2]:
        _check_theta(a)
    assert sheets == [], f"the page's updates sent stylesheets again: {sheets}"


@pytest.mark.slow
def test_the_page_answers_every_slider(server: str, record_property: Any) -> None:
    sync_playwright = _playwright()
    times = []
    with sync_playwright() as p:
        browser, page, readout = _open(p, server)
        _, ms = _drag(page, readout, "ell_ec", 6)
        times.append(("first move (softness)", ms))
        for slider, dx in (("theta_Y0", 12), ("sv_over_sl", 20), ("lam_inf", 20),
                           ("ell_ec", 20)):
            before = _attrs(readout)
            shown, ms = _drag(page, readout, slider, dx)
            key = {"ell_ec": "ell-ec"}.get(slider, slider.replace("_", "-").lower())
            assert float(shown[key]) > float(before[key]), (slider, before, shown)
            _check_theta(shown)
            times.append((slider, ms))
        # the other geometry: a cold start the first time
        readout.evaluate(_WATCH)
        page.get_by_role("button", name="axisymmetric").click()
        shown, ms = _updated(page, readout)
        assert shown["geometry"] == "axisymmetric"
        _check_theta(shown)
        times.append(("geometry (cold start)", ms))
        # theta_Y^0 far beyond 48.19 deg: refused (the dry substrate's tension), said on the page
        shown, ms = _drag(page, readout, "theta_Y0", 250)
        assert shown["theta-l"] == ""
        alert = page.get_by_text("The model refuses these parameters")
        assert alert.is_visible() and "theta_Y0" in alert.inner_text()
        times.append(("refusal", ms))
        browser.close()
    _report(record_property, "explorer_response_ms_all", times)
