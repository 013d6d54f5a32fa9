import os

# Plots render off-screen in tests and CI.
os.environ.setdefault("MPLBACKEND", "Agg")


import importlib.util  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

_ROOT = Path(__file__).resolve().parent.parent


def doc_outputs_module():
    """scripts/doc_outputs.py as a module (the docs' shown outputs, run and compared)."""
    if "doc_outputs" not in sys.modules:
        spec = importlib.util.spec_from_file_location("doc_outputs", _ROOT / "scripts" / "doc_outputs.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules["doc_outputs"] = mod  # its dataclasses look their module up
        spec.loader.exec_module(mod)
    return sys.modules["doc_outputs"]


@pytest.fixture(scope="session")
def doc_page_run(tmp_path_factory):
    """Run a documentation page's marked blocks once per test run: page -> (steps, its folder)."""
    done = {}

    def get(page: Path):
        page = Path(page).resolve()
        if page not in done:
            folder = tmp_path_factory.mktemp(page.stem)
            steps, _ = doc_outputs_module().run(page, folder)
            done[page] = (steps, folder)
        return done[page]

    return get
