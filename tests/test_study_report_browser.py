"""A study's report in a real browser (headless Chromium through Selenium), as the run report's.

At 1400 x 900 px the page must raise no console error, decode every image, and show the
verdict table (design points x epistemic points, each design point's robust verdict) within
the first screen. The checks themselves are those of ``test_report_browser.py`` (whose
``test_each_check_can_fail`` proves that each can fail).
"""

import pytest

import reentry_mc as rm
from reentry_mc.study_report import build_study_report
from study_texts import SIDE_FORCE
from test_report_browser import CHROMEDRIVER, CHROMIUM, HEIGHT, _screenshot, browser, check_page  # noqa: F401

pytestmark = pytest.mark.skipif(
    CHROMIUM is None or CHROMEDRIVER is None,
    reason="headless Chromium is not installed (apt-get install -y chromium chromium-driver)",
)

STUDY = f"""
[study]
n = 40
seed = 2
[design.deploy_altitude]
key = "deployment.altitude_m"
values = [4000.0, 6000.0]
{SIDE_FORCE}
[epistemic.cs_spread]
key = "dispersions.cs_scale.sigma"
min = 0.25
max = 0.6
[epistemic]
points = 2
"""


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    d = tmp_path_factory.mktemp("study-browser")
    (d / "study.toml").write_text(STUDY)
    rm.run_study(d / "study.toml", out=d / "study.ds", progress=False, return_frame=False)
    limits = d / "limits.toml"
    limits.write_text(
        "[requirement]\ncoverage = 0.9\nconfidence = 0.9\n[limits]\nr_deploy_dps = { max = 60 }\n"
        "qbar_deploy_pa = { max = 7500 }\n"
    )
    out = build_study_report(d / "study.ds", d / "study.html", limits=limits, n_boot=200)
    return d, out


def test_first_screen_shows_the_study_verdict_table(browser, page):  # noqa: F811
    d, out = page
    got = check_page(browser, d / "study.html")
    assert got["problems"] == []
    # trade, a p-box per limited quantity (|r|, qbar), the drivers of the epistemic spread
    assert len(got["images"]) == 4
    text = got["box"]["text"]
    assert "robust verdict" in text and "d0: deploy_altitude = 4000" in text and "d1: deploy_altitude = 6000" in text
    for v in out["verification"].designs["verdict"]:
        assert v in text
    assert "paper-calibrated" in text and "smooth cylinder" in text
    # every cell of the table is inside the first screen
    bottom = browser.execute_script(
        "const t = document.getElementById('study-verdict-table'); return t.getBoundingClientRect().bottom;"
    )
    assert 0 < bottom <= HEIGHT
    _screenshot(browser, d / "study.png")


def test_the_calibration_section_renders_and_the_verdict_stays_on_the_first_screen(browser, page, tmp_path):  # noqa: F811
    import warnings

    import numpy as np
    import pandas as pd

    from reentry_mc.flights import FlightWarning

    d, _ = page
    df = rm.read_results(d / "study.ds")
    rows = df[(df.design_point == 0) & (df.epistemic_point == 0) & df.status.eq("ok")].head(2)
    flights = pd.DataFrame(
        {
            "flight": ["a", "b"],
            "transverse_dps": np.hypot(rows["q_deploy_dps"], rows["r_deploy_dps"]).to_numpy(),
            "transverse_sigma_dps": 1.0,
        }
    )
    flights.to_csv(tmp_path / "flights.csv", index=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FlightWarning)
        rm.calibrate(d / "study.ds", tmp_path / "flights.csv", out=tmp_path / "posterior.parquet")
    limits = d / "limits.toml"
    build_study_report(
        d / "study.ds", tmp_path / "cal.html", limits=limits, n_boot=200, posterior=tmp_path / "posterior.parquet"
    )
    got = check_page(browser, tmp_path / "cal.html")
    assert got["problems"] == []
    assert len(got["images"]) == 5  # and the posterior p-box
    assert "After 2 past flight(s): posterior probability of PASS" in got["box"]["text"]
    section = browser.execute_script(
        "const s = document.getElementById('calibration'); s.scrollIntoView();"
        "const t = document.getElementById('posterior-verdict').getBoundingClientRect();"
        "return [s.innerText, t.height];"
    )
    assert section[0] == "What past flights say" and section[1] > 0
    _screenshot(browser, tmp_path / "calibration.png")
