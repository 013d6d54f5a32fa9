"""The report in a real browser: headless Chromium (the Debian package) through Selenium.

At a 1400 x 900 viewport the page must raise no console error, decode every image, and
show the verdict within the first screen (its box between 0 and 900 px). Variants of the
page (the verdict pushed down, a broken image, a script error) prove that each check can
fail. The screenshot is saved next to the test's files (and to ``$REENTRY_MC_SCREENSHOT``
when set, to look at).

CI installs chromium and chromium-driver (``.ci/run``); elsewhere the test is skipped when
they are missing.
"""

import importlib.util
import os
import shutil
from pathlib import Path

import pytest

import reentry_mc as rm
from reentry_mc.report import build_report

#: The first screen of the report: a 1400 x 900 px browser viewport.
WIDTH, HEIGHT = 1400, 900

_spec = importlib.util.spec_from_file_location(
    "browser_check", Path(__file__).resolve().parents[1] / "scripts" / "browser_check.py"
)
browser_check = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(browser_check)

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")
webdriver = pytest.importorskip("selenium.webdriver", reason="selenium (the test extra) is not installed")
MISSING = browser_check.missing_reason()
pytestmark = pytest.mark.skipif(MISSING is not None, reason=MISSING or "")


@pytest.fixture(scope="module")
def browser():
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    for a in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--hide-scrollbars",
        f"--window-size={WIDTH},{HEIGHT}",
    ):
        opts.add_argument(a)
    opts.binary_location = CHROMIUM
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    d = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    try:
        # the viewport itself (the window's size includes no-longer-drawn browser chrome in headless mode)
        d.execute_cdp_cmd(
            "Emulation.setDeviceMetricsOverride",
            {"width": WIDTH, "height": HEIGHT, "deviceScaleFactor": 1, "mobile": False},
        )
        yield d
    finally:
        d.quit()


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    d = tmp_path_factory.mktemp("browser")
    path = d / "runs.parquet"
    rm.run_dispersions(n=120, seed=1, out=path, histories=10, progress=False, return_frame=False)
    rm.replay(path, worst=3, out=rm.results.replays_path(path))
    limits = d / "limits.toml"
    limits.write_text(
        "[requirement]\ncoverage = 0.95\nconfidence = 0.9\n[limits]\nr_deploy_dps = { max = 150 }\n"
        "qbar_deploy_pa = { max = 5000 }\nmach_deploy = { max = 0.6 }\nalpha_deploy_deg = { min = 60, max = 120 }\n"
    )
    build_report(path, d / "plain.html")
    build_report(path, d / "limits.html", limits=limits)
    return d


def check_page(driver, path) -> dict:
    """Open ``path`` and return what the test judges: console errors, undecoded images, the
    verdict's box and the viewport."""
    driver.get_log("browser")  # drop what an earlier page logged
    driver.get("file://" + os.path.abspath(path))
    images = driver.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        "Promise.all(Array.from(document.images).map(i => i.decode().then(() => null, () => null)))"
        ".then(() => done(Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth, i.naturalHeight])));"
    )
    box = driver.execute_script(
        "const v = document.getElementById('verdict'); if (!v) return null;"
        "const r = v.getBoundingClientRect(); return {top: r.top, bottom: r.bottom, height: r.height, text: v.innerText};"
    )
    view = driver.execute_script("return [window.innerWidth, window.innerHeight, window.scrollY];")
    errors = [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]
    problems = []
    if errors:
        problems.append(f"console errors: {errors}")
    bad = [i for i in images if not i[1] or i[2] <= 0 or i[3] <= 0]
    if bad or not images:
        problems.append(f"images not decoded: {bad or 'none on the page'}")
    if box is None:
        problems.append("no element with id 'verdict'")
    elif not (0 <= box["top"] and box["bottom"] <= HEIGHT and box["height"] > 0):
        problems.append(
            f"the verdict's box {box['top']:.0f}-{box['bottom']:.0f} px is not within the first {HEIGHT} px"
        )
    return {"problems": problems, "images": images, "box": box, "view": view}


def _screenshot(driver, path):
    driver.save_screenshot(str(path))
    extra = os.environ.get("REENTRY_MC_SCREENSHOT")
    if extra:
        shutil.copyfile(path, os.path.join(extra, os.path.basename(path)) if os.path.isdir(extra) else extra)


@pytest.mark.parametrize("name", ["plain", "limits"])
def test_first_screen_shows_the_verdict(browser, pages, name):
    got = check_page(browser, pages / f"{name}.html")
    assert got["view"] == [WIDTH, HEIGHT, 0]
    assert got["problems"] == []
    assert len(got["images"]) == 5  # distribution, drivers, worst-case histories, convergence, envelope
    text = got["box"]["text"]
    if name == "limits":
        assert "FAIL" in text or "PASS" in text
        for q in ("all limits jointly", "r_deploy_dps", "qbar_deploy_pa", "mach_deploy", "alpha_deploy_deg"):
            assert q in text
    else:
        assert "P99 of |r|" in text and "P99.73 of |r|" in text and "n = 120" in text
        assert "deg/s or failed)" in text and "deg/s | ok)" in text
    _screenshot(browser, pages / f"{name}.png")
    with open(pages / f"{name}.png", "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"


def _variant(pages, name, edit):
    text = (pages / "plain.html").read_text(encoding="utf-8")
    out = pages / f"variant-{name}.html"
    out.write_text(edit(text), encoding="utf-8")
    return out


def test_each_check_can_fail(browser, pages):
    # the verdict moved below the identity and dispersion tables
    def move_down(t):
        a, b = t.index('<section id="verdict">'), t.index("</section>") + len("</section>")
        section, rest = t[a:b], t[:a] + t[b:]
        at = rest.index('<h2 id="envelope-section">')
        return rest[:at] + section + rest[at:]

    got = check_page(browser, _variant(pages, "moved", move_down))
    assert len(got["problems"]) == 1 and "not within the first 900 px" in got["problems"][0], got["problems"]
    # a broken image
    got = check_page(
        browser,
        _variant(pages, "image", lambda t: t.replace("data:image/png;base64,iVBOR", "data:image/png;base64,AAAA", 1)),
    )
    assert any("images not decoded" in p for p in got["problems"]), got[
        "problems"
    ]  # (Chromium also logs it as an error)
    assert not any("verdict" in p for p in got["problems"])
    # a script error in the console
    got = check_page(
        browser,
        _variant(pages, "console", lambda t: t.replace("</body>", "<script>undefined_function()</script></body>")),
    )
    assert len(got["problems"]) == 1 and "console errors" in got["problems"][0], got["problems"]
