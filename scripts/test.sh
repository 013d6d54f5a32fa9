#!/usr/bin/env bash
# Install the package from this tree with its test tools, then run every check: the
# formatters and linters (cargo fmt, clippy, ruff, mypy), the documentation site with
# warnings as errors, the Rust core's tests, then the Python suite. Used by .ci/run
# (inside a fresh virtual environment).
#
# The install keeps the kind the environment already has: an editable install of this
# package is rebuilt editable, a regular one (`pip install .`) stays regular, and a fresh
# environment gets an editable one (what CI and development use). It says which on its
# first line; REENTRY_MC_TEST_INSTALL=editable|regular chooses instead.
set -euo pipefail
cd "$(dirname "$0")/.."
mode="${REENTRY_MC_TEST_INSTALL:-$(python3 scripts/install_mode.py)}"
pytest_args=()
case "$mode" in
    editable)
        echo "scripts/test.sh: installing reentry-mc from $(pwd) as an editable install, with its test tools (pip install -e \".[test]\")"
        python3 -m pip install --quiet --disable-pip-version-check -e ".[test]"
        ;;
    regular)
        echo "scripts/test.sh: installing reentry-mc from $(pwd) as a regular install, with its test tools (pip install \".[test]\")"
        python3 -m pip install --quiet --disable-pip-version-check ".[test]"
        # the docstring examples of the installed package, not of python/reentry_mc/ (that
        # folder holds no compiled core: collecting it would put it first on sys.path, for
        # this process and the Dask workers it starts)
        pytest_args=(tests --pyargs reentry_mc)
        ;;
    *)
        echo "scripts/test.sh: REENTRY_MC_TEST_INSTALL must be editable or regular, not '$mode'" >&2
        exit 2
        ;;
esac
# the report's browser test needs Debian's chromium and chromium-driver: say so when it will be skipped
python3 scripts/browser_check.py || true
cargo fmt --all --check
cargo clippy --locked --workspace --all-targets -- -D warnings
python3 -m ruff format --check --quiet .
python3 -m ruff check --quiet .
# the package's types (settings in pyproject.toml's [tool.mypy])
python3 -m mypy
# the site, built into a temporary folder (NO_MKDOCS_2_WARNING: silence Material's notice
# about a future MkDocs, which is not a warning about this site)
site_dir="$(mktemp -d)"
trap 'rm -rf "$site_dir"' EXIT
NO_MKDOCS_2_WARNING=1 python3 -m mkdocs build --strict --quiet --site-dir "$site_dir"
cargo test --locked --release -p reentry_core
# -rfEs: every failed, erroring and skipped test, the skipped ones with their reason
python3 -m pytest -q -rfEs "${pytest_args[@]}"
