"""The validation report in a real browser: Debian's headless Chromium driven by Playwright.

No browser is downloaded: Playwright launches ``/usr/bin/chromium`` (``apt-get install chromium``).
Skipped when Playwright or Chromium is absent. A screenshot is kept in ``tests/artifacts/``.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

from fwav_ident.pipeline.report import build_report
from test_report import FIXED_INFO, fabricate_results

CHROMIUM = Path("/usr/bin/chromium")
ARTIFACTS = Path(__file__).resolve().parent / "artifacts"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api")
    if not CHROMIUM.exists():
        pytest.skip("Debian's chromium is not installed (apt-get install chromium)")
    with sync_api.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


def test_report_in_headless_chromium(browser, tmp_path, monkeypatch):
    """The fabricated report with the uncertainty results (the section's bands, optimum and
    attribution tables and figures, the Fisher line beside a fit, the flight table's predicted
    band): every figure decodes, every link resolves, no console error, the tables render."""
    from test_report_uncertainty import flight_with_band, uncertainty_inputs

    monkeypatch.chdir(tmp_path)             # the band figures are found under results/ (cwd)
    inputs = fabricate_results(tmp_path)
    inputs.uncertainty = uncertainty_inputs(tmp_path)
    flight_with_band(tmp_path, inputs)
    index = build_report(inputs, tmp_path / "reports" / "validation", info=FIXED_INFO)
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    console_errors, page_errors, failed = [], [], []
    page.on("console", lambda m: console_errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: page_errors.append(str(e)))
    page.on("requestfailed", lambda r: failed.append(r.url))
    page.goto(index.as_uri(), wait_until="load")
    for sid in ("submodels", "flight-section"):                # a reader opens the two sections
        page.locator(f"details#{sid} > summary").click()
    page.evaluate("() => Promise.all(Array.from(document.images).map(i => i.decode().catch(() => null)))")

    images = page.evaluate("() => Array.from(document.images).map(i => [i.getAttribute('src'), i.naturalWidth])")
    assert images, "the report shows no figure"
    assert [src for src, w in images if w <= 0] == []

    links = page.evaluate("() => Array.from(document.querySelectorAll('a[href]')).map(a => a.getAttribute('href'))")
    ids = set(page.evaluate("() => Array.from(document.querySelectorAll('[id]')).map(e => e.id)"))
    broken = []
    for href in links:
        if href.startswith("#"):
            if href[1:] not in ids:
                broken.append(href)
        elif not urlparse(href).scheme:
            if not (index.parent / unquote(href.split("#")[0])).exists():
                broken.append(href)
    assert broken == []
    toc = page.evaluate("() => Array.from(document.querySelectorAll('nav.toc a')).map(a => a.getAttribute('href'))")
    assert len(toc) >= 10

    rejected = page.locator("#rejected-table tbody tr")
    assert rejected.count() == 1
    assert "bad_pack" in rejected.first.inner_text()
    servo = json.loads(Path(next(p for p in inputs.params if "/servo/" in p)).read_text())
    table = page.locator(f"table.params[data-model='servo'][data-form='{servo['form']}']")
    assert table.count() == 1
    assert table.locator("tbody tr").count() == len(servo["parameters"])
    assert page.locator("table.params[data-success='false']").count() == 1  # the failed battery fit
    colour = page.eval_on_selector(".group.failed h3", "e => getComputedStyle(e).color")
    assert colour == "rgb(207, 34, 46)"  # shown in red

    _uncertainty_and_flight_band(page)

    assert console_errors == [] and page_errors == [] and failed == []
    ARTIFACTS.mkdir(exist_ok=True)
    shot = ARTIFACTS / "report.png"
    page.screenshot(path=str(shot), full_page=True)
    page.close()
    assert shot.stat().st_size > 10_000
    shutil.copyfile(index, ARTIFACTS / "report.html")



def _uncertainty_and_flight_band(page):
    sec = page.locator("section#uncertainty")
    assert sec.locator("#uncertainty-propagation").is_visible()
    assert sec.locator("#bands-table tbody tr").count() == 2           # 800 and 900 mAh
    assert sec.locator("#optimum-table tbody tr").count() >= 1
    att = sec.locator("#attribution-table tbody tr")
    assert att.count() == 4 and att.first.is_visible()
    assert "wing" in att.first.inner_text()
    widths = page.evaluate("() => Array.from(document.querySelectorAll('section#uncertainty img'))"
                           ".map(i => i.naturalWidth)")
    # the three band figures (endurance, net lift, net lift over the discharge) and the attribution
    assert len(widths) == 4 and min(widths) > 0
    fisher = page.locator(".fisher-check[data-identifiable='false']")
    assert fisher.count() == 1 and fisher.first.is_visible()
    assert "second C-rate" in fisher.first.inner_text()
    flight = page.locator("table.flight-model[data-model-run='f1_tlog']")
    assert flight.is_visible()
    head = flight.locator("thead").inner_text()
    assert "lift band [N]" in head and "current in band" in head
    cells = flight.locator("tbody td.band-inside, tbody td.band-outside")
    assert cells.count() == 4 and set(cells.all_inner_texts()) <= {"inside", "outside"}
