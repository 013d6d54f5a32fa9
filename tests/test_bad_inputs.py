"""Inputs a user can get wrong, each with one clear answer (exit code 2 and one line from the
command line, a ReentryError from the API), and nothing lost: the bound on a run's size, a
damaged results file, a vehicle file's non-numbers, a dispersions file's missing fields,
command-line errors in the command line's words, the read-only metadata, ``--until``'s exit
code, and how scripts/test.sh installs and says what it skips."""

from __future__ import annotations

import importlib.util
import json
import os
import pickle
import re
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

import reentry_mc as rm
from reentry_mc import cli
from reentry_mc.errors import ConfigError, InvalidParameterError, ResultsFileError
from reentry_mc.montecarlo import MAX_N

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "reentry_mc.cli"]


def run_cli(*args, cwd=None):
    return subprocess.run([*CLI, *map(str, args)], capture_output=True, text=True, cwd=cwd)


def one_error_line(r, code=2):
    assert r.returncode == code, (r.returncode, r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("reentry-mc: error: ") and "Traceback" not in r.stderr, r.stderr
    return lines[0]


# ------------------------------------------------------------------ the size of a run
def test_a_count_above_the_bound_is_refused_with_the_time_it_would_take(tmp_path):
    out = tmp_path / "big.parquet"
    line = one_error_line(run_cli("run", "-n", "99999999999999999999", "-o", out))
    assert "invalid -n: 99999999999999999999 (allowed: an integer >= 1 and <= 1 000 000 000" in line, line
    m = re.search(
        r"would take about (\d+) (days|hours|minutes) on this machine \(([\d,]+) samples/s, measured just now", line
    )
    assert m, line
    # the stated time is the bound over the stated rate
    rate = float(m.group(3).replace(",", ""))
    days = {"days": 1, "hours": 1 / 24, "minutes": 1 / 1440}[m.group(2)] * int(m.group(1))
    assert days == pytest.approx(MAX_N / rate / 86400, rel=0.05, abs=1.0)
    assert not out.exists() and not any(p.name.startswith(".") for p in tmp_path.iterdir())
    line = one_error_line(run_cli("run", "--until", "r_deploy_dps:p99/90 rel 0.02", "--max-n", MAX_N + 1, "-o", out))
    assert line.startswith(f"reentry-mc: error: invalid --max-n: {MAX_N + 1} (allowed:"), line
    line = one_error_line(run_cli("run", "-n", 4, "--histories", MAX_N + 1, "-o", out))
    assert "invalid --histories" in line and "None" not in line, line
    for kw in ({"n": MAX_N + 1}, {"n": 2**70}, {"until": "r_deploy_dps:p99/90 rel 0.02", "max_n": MAX_N + 1}):
        with pytest.raises(InvalidParameterError, match=r"<= 1 000 000 000"):
            rm.run_dispersions(progress=False, **kw)
    with pytest.raises(InvalidParameterError, match=r"invalid sobol_base: .*sobol_base <= "):
        rm.run_dispersions(design="sobol", sobol_base=2**40, progress=False)
    assert rm.run_dispersions(n=2, progress=False).shape[0] == 2  # the bound leaves ordinary runs alone


# ------------------------------------------------------------------ a damaged results file
@pytest.fixture(scope="module")
def results(tmp_path_factory):
    d = tmp_path_factory.mktemp("damaged")
    path = d / "runs.parquet"
    rm.run_dispersions(n=2000, seed=3, out=str(path), histories=4, progress=False, return_frame=False)
    (d / "limits.toml").write_text(
        "[requirement]\ncoverage = 0.9\nconfidence = 0.9\n[limits]\nr_deploy_dps = { max = 1000 }\n"
    )
    return path


def damage(path: Path, out: Path) -> Path:
    """A copy of ``path`` with 50 kB of zeros written into its middle."""
    data = bytearray(path.read_bytes())
    mid = len(data) // 2
    data[mid - 25_000 : mid + 25_000] = bytes(50_000)
    out.write_bytes(bytes(data))
    return out


def test_every_command_refuses_a_damaged_file(results, tmp_path):
    bad = damage(results, tmp_path / "bad.parquet")
    limits = results.parent / "limits.toml"
    assert run_cli("verify", results, "--limits", limits).returncode == 0  # the whole file passes
    for cmd in (
        ["verify", bad, "--limits", limits],
        ["stats", bad],
        ["report", bad, "-o", tmp_path / "r.html"],
        ["replay", bad, "--sample", "3", "-o", tmp_path / "rep"],
    ):
        line = one_error_line(run_cli(*cmd))
        assert f"invalid results file '{bad}': damaged" in line, (cmd, line)
    assert not (tmp_path / "r.html").exists() and not (tmp_path / "rep").exists()
    # the API, whichever columns it reads
    for cols in (None, ["sample", "status", "r_deploy_dps"]):
        with pytest.raises(ResultsFileError, match="damaged") as e:
            rm.read_results(bad, columns=cols)
        assert e.value.reason == "damaged"
    with pytest.raises(ResultsFileError, match="damaged"):
        rm.verify(str(bad), str(limits))


def test_the_files_carry_page_checksums_and_old_files_without_them_still_read(results, tmp_path):
    f = pq.ParquetFile(results)
    assert f.metadata.num_row_groups >= 1
    # a file written without checksums (as before) reads, and its damage is still found by decoding
    old = tmp_path / "old.parquet"
    pq.write_table(pq.read_table(results), old, compression="zstd")
    assert rm.read_results(old).equals(rm.read_results(results))
    rm.results.check_integrity(old)
    # the checksums are what finds damage that decodes: flip one byte of a value inside a page
    t = pq.read_table(results)
    plain = tmp_path / "plain.parquet"
    pq.write_table(t, plain, compression="none", write_page_checksum=True)
    data = bytearray(plain.read_bytes())
    i = data.find(b"ok") + 1  # inside the status column's plain-encoded values
    data[i] ^= 0x01
    flipped = tmp_path / "flipped.parquet"
    flipped.write_bytes(bytes(data))
    with pytest.raises(ResultsFileError, match="damaged"):
        rm.results.check_integrity(flipped)


def test_damaged_histories_and_dataset_parts_are_refused(results, tmp_path):
    from reentry_mc.results import (
        METADATA_KEY,
        read_histories,
        read_results,
        write_common_metadata,
        write_partition,
    )

    hist = Path(str(results) + ".histories")
    assert len(read_histories(hist)) > 0
    parts = sorted(hist.glob("part-*.parquet"))
    copy = tmp_path / "h.histories"
    copy.mkdir()
    for p in parts:
        (copy / p.name).write_bytes(p.read_bytes())
    target = copy / parts[0].name
    data = bytearray(target.read_bytes())
    data[len(data) // 3 : len(data) // 3 + 200] = bytes(200)
    target.write_bytes(bytes(data))
    with pytest.raises(ResultsFileError, match="damaged"):
        read_histories(copy)
    # a dataset folder (a distributed run's output) with one damaged part
    df = read_results(results)
    meta = json.loads(pq.read_schema(results).metadata[METADATA_KEY])
    folder = tmp_path / "dataset"
    folder.mkdir()
    text = json.dumps(meta, sort_keys=True)
    write_partition(str(folder), 0, df.iloc[:1000].reset_index(drop=True), text)
    write_partition(str(folder), 1000, df.iloc[1000:].reset_index(drop=True), text)
    write_common_metadata(str(folder), text)
    assert len(read_results(folder)) == 2000
    damage(folder / "part-000000001000.parquet", folder / "part-000000001000.parquet")
    with pytest.raises(ResultsFileError, match="damaged"):
        read_results(folder, columns=["sample", "status"])


# ------------------------------------------------------------------ the vehicle file's numbers
def _numeric_keys(text: str):
    """(section, key, line) of every `key = number` line of a vehicle file."""
    section = ""
    for i, line in enumerate(text.splitlines(), start=1):
        m = re.match(r"^\[(\w+)\]$", line)
        if m:
            section = m.group(1)
        m = re.match(r"^(\w+) = -?[\d.]+(e-?\d+)?$", line)
        if m and section:
            yield section, m.group(1), i


@pytest.mark.parametrize(
    "value, got",
    [
        ("nan", "nan"),
        ("inf", "inf"),
        ("-inf", "-inf"),
        ('"heavy"', 'the string "heavy"'),
        ("true", "true"),
        ("[1, 2]", "an array"),
    ],
)
def test_every_numeric_key_refuses_a_non_number_with_its_line(value, got, tmp_path):
    text = rm.Vehicle.template()
    keys = list(_numeric_keys(text))
    assert len(keys) > 20 and ("mass", "mass_kg", keys[0][2]) in keys
    lines = text.splitlines()
    for section, key, n in keys:
        bad = "\n".join(f"{key} = {value}" if i == n else x for i, x in enumerate(lines, start=1)) + "\n"
        with pytest.raises(ConfigError) as e:
            rm.Vehicle.from_toml_text(bad)
        assert (e.value.key, e.value.line) == (f"{section}.{key}", n), (section, key, str(e.value))
        assert e.value.reason == f"expected a finite number, got {got}", str(e.value)
        assert "f64" not in str(e.value) and "null" not in str(e.value)
    # the command line: the file, the key, the line
    path = tmp_path / "v.toml"
    section, key, n = keys[0]
    path.write_text("\n".join(f"{key} = {value}" if i == n else x for i, x in enumerate(lines, start=1)) + "\n")
    line = one_error_line(run_cli("vehicle", "check", path))
    assert line == f"reentry-mc: error: {path}: mass.mass_kg (line {n}): expected a finite number, got {got}", line


# ------------------------------------------------------------------ a dispersions file's fields
@pytest.mark.parametrize(
    "body, want",
    [
        (
            '[dispersions.cs_scale]\ndist = "normal"\nmean = 1.0\n',
            r"invalid dispersions\.cs_scale \(line 1\): missing field std",
        ),
        (
            '[dispersions.cs_scale]\ndist = "normal"\nmean = 1.0\nstd = "wide"\n',
            r'invalid dispersions\.cs_scale\.std \(line 4\): "wide" \(allowed: a finite number\)',
        ),
        (
            '[dispersions.cs_scale]\ndist = "normal"\nmean = true\nstd = 0.1\n',
            r"invalid dispersions\.cs_scale\.mean \(line 3\): true ",
        ),
        (
            '# mine\n[dispersions]\ncs_scale = { dist = "normal", mean = 1.0 }\n',
            r"invalid dispersions\.cs_scale \(line 3\): missing field std",
        ),
        (
            "[dispersions.cs_scale]\nmean = 1.0\nstd = 0.1\n",
            r"invalid dispersions\.cs_scale \(line 1\): missing field dist",
        ),
    ],
)
def test_a_dispersions_files_errors_name_the_field_and_its_line(body, want, tmp_path):
    path = tmp_path / "d.toml"
    path.write_text(body)
    with pytest.raises(InvalidParameterError, match=want) as e:
        rm.DispersionSpec.from_toml(path)
    assert "None" not in str(e.value) and str(e.value).startswith(f"{path}: "), str(e.value)
    line = one_error_line(run_cli("run", "-n", 2, "-o", tmp_path / "o.parquet", "--dispersions", path))
    assert re.search(want, line), line


# ------------------------------------------------------------------ the command line's words
def test_command_line_errors_name_the_users_file_not_a_python_parameter(tmp_path):
    sobol = tmp_path / "sobol.parquet"
    rm.run_dispersions(design="sobol", sobol_base=2, out=str(sobol), progress=False, return_frame=False)
    limits = tmp_path / "l.toml"
    limits.write_text("[requirement]\ncoverage = 0.9\nconfidence = 0.9\n[limits]\nr_deploy_dps = { max = 1000 }\n")
    line = one_error_line(run_cli("verify", sobol, "--limits", limits))
    assert f"invalid {sobol}: a Sobol design" in line and "invalid df" not in line, line
    assert "DataFrame" not in line and "design='random'" not in line, line
    line = one_error_line(run_cli("replay", sobol, "--sample", "999999", "-o", tmp_path / "rep"))
    assert line.startswith("reentry-mc: error: invalid --sample: 999999"), line
    # every message of the API's words that the command line rewrites
    for api, words in (
        ("invalid df: missing column 'x'", f"invalid {sobol}: missing column 'x'"),
        ("invalid n_base: 3", "invalid --sobol-base: 3"),
        (
            "(allowed: None, 'all', k >= 0 for the first k samples, or a list of sample indices)",
            "(allowed: 'all', k >= 0 for the first k samples, or indices i,j,k)",
        ),
    ):
        got = cli.user_message(ValueError(api), type("A", (), {"results": str(sobol)})())
        assert got == words, got


# ------------------------------------------------------------------ the read-only metadata
def test_a_results_frames_metadata_is_read_only_at_the_top_level_too(tmp_path):
    df = rm.run_dispersions(n=4, seed=2, progress=False)
    for change in (
        lambda a: a.__setitem__("seed", 5),
        lambda a: a.__delitem__("seed"),
        lambda a: a.pop("n"),
        lambda a: a.update(seed=5),
        lambda a: a.clear(),
        lambda a: a.popitem(),
    ):
        with pytest.raises(TypeError, match=r"record of the run and is read-only"):
            change(df.attrs)
    assert df.attrs["seed"] == 2 and df.attrs["n"] == 4
    df.attrs["note"] = "mine"  # a key of one's own
    df.attrs["note"] = "changed"
    del df.attrs["note"]
    # a frame derived from it gets its own plain copy: changing it leaves the run's record alone
    ok = df[df.status == "ok"]
    ok.attrs["seed"] = 7
    assert df.attrs["seed"] == 2
    # a pickled frame comes back with the same metadata (pandas rebuilds attrs as a plain dict)
    assert dict(pickle.loads(pickle.dumps(df)).attrs) == dict(df.attrs)
    path = tmp_path / "r.parquet"
    rm.run_dispersions(n=4, seed=2, out=str(path), progress=False, return_frame=False)
    with pytest.raises(TypeError):
        rm.read_results(path).attrs["vehicle"] = {}


# ------------------------------------------------------------------ run --until's exit code
def test_until_exits_6_when_it_stops_at_max_n_without_meeting_its_rule(tmp_path):
    codes = [
        v for k, v in vars(cli).items() if k.startswith("EXIT_") and k not in ("EXIT_SIGNAL_BASE", "EXIT_INTERRUPTED")
    ]
    assert len(codes) == len(set(codes)) and cli.EXIT_UNTIL_NOT_MET == 6
    out = tmp_path / "u.parquet"
    r = run_cli("run", "--until", "r_deploy_dps:p99/90 rel 0.00001", "--max-n", 1024, "-o", out, "-q")
    assert r.returncode == 6 and out.exists(), (r.returncode, r.stderr)
    assert "max_n reached" in r.stdout and "was not met" in r.stderr, r.stdout
    r = run_cli("run", "--until", "r_deploy_dps:p99/90 rel 10", "--max-n", 2048, "-o", tmp_path / "v.parquet", "-q")
    assert r.returncode == 0 and "rule met" in r.stdout, (r.returncode, r.stdout, r.stderr)
    assert "Exit code" in run_cli("run", "--help").stdout and " 6 " in run_cli("run", "--help").stdout


# ------------------------------------------------------------------ scripts/test.sh
def _script(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_test_sh_keeps_the_kind_of_install_and_says_what_it_skips(tmp_path):
    mode = _script("install_mode")
    # a distribution of the kind pip writes: direct_url.json with dir_info.editable
    site = tmp_path / "site"
    for name, editable in (("regular_pkg", False), ("editable_pkg", True)):
        info = site / f"{name}-1.0.dist-info"
        info.mkdir(parents=True)
        (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n")
        (info / "direct_url.json").write_text(json.dumps({"url": "file:///x", "dir_info": {"editable": editable}}))
    sys.path.insert(0, str(site))
    try:
        assert mode.install_mode("regular_pkg") == "regular"
        assert mode.install_mode("editable_pkg") == "editable"
        assert mode.install_mode("no-such-package-here") == "editable"
    finally:
        sys.path.remove(str(site))
    text = (ROOT / "scripts" / "test.sh").read_text()
    assert 'pip install --quiet --disable-pip-version-check ".[test]"' in text and "install_mode.py" in text
    assert "pytest -q -rfEs" in text and "browser_check.py" in text
    check = _script("browser_check")
    why = check.missing_reason(which=lambda name: None if name == "chromedriver" else f"/usr/bin/{name}")
    assert (
        "chromedriver" in why and "apt-get install -y chromium chromium-driver" in why and "chromium browser" not in why
    )
    assert check.missing_reason(which=lambda name: f"/usr/bin/{name}") is None
