"""Whether the report's browser test can run here: headless Chromium and its driver.

    python3 scripts/browser_check.py     # prints what is missing (and exits 1), or nothing

Both come from Debian's packages ``chromium`` and ``chromium-driver``; the browser test
(``tests/test_report_browser.py``) is skipped with this reason when either is missing, and
``scripts/test.sh`` prints it before the suite runs.
"""

from __future__ import annotations

import shutil
import sys

#: The Debian packages of the browser test.
PACKAGES = ("chromium", "chromium-driver")


def missing_reason(which=shutil.which) -> str | None:
    """Why the browser test cannot run (naming what is missing and the packages), or None."""
    gone = []
    if which("chromium") is None and which("chromium-browser") is None:
        gone.append("the chromium browser")
    if which("chromedriver") is None:
        gone.append("its driver chromedriver")
    if not gone:
        return None
    return (
        f"the report's browser test is skipped: {' and '.join(gone)} not found on PATH "
        f"(Debian: apt-get install -y {' '.join(PACKAGES)})"
    )


if __name__ == "__main__":
    why = missing_reason()
    if why:
        print(why)
        sys.exit(1)
