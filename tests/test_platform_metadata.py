"""A results file records its writer's platform; a replay that differs says which columns
differ by how much, and names the platform difference or the version difference.

The rows do not depend on the platform (tests/test_bit_determinism.py); what a replay
blames is checked on files whose metadata says they came from another machine or version
(written here, their metadata then edited), and on the files of reentry-mc 0.1.0 in
tests/data, whose rows this version reproduces to a few ulp only.
"""

from __future__ import annotations

import json
import platform
import re
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import reentry_mc as rm
from reentry_mc import machine
from reentry_mc.errors import ReplayMismatchError
from reentry_mc.results import METADATA_KEY

DATA = Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("platform") / "runs.parquet"
    rm.run_dispersions(n=6, seed=4, out=path, progress=False, return_frame=False)
    return path


def _rewrite(src: Path, dst: Path, *, meta_update=None, sample=None, column=None, factor=1.0):
    """A copy of a results file with its metadata updated and one value scaled by ``factor``."""
    t = pq.read_table(src)
    meta = json.loads(pq.read_schema(src).metadata[METADATA_KEY])
    for k, v in (meta_update or {}).items():
        if isinstance(v, dict) and isinstance(meta.get(k), dict):
            meta[k] = {**meta[k], **v}
        else:
            meta[k] = v
    if column is not None:
        df = t.to_pandas()
        i = int(np.flatnonzero(df["sample"].to_numpy() == sample)[0])
        col = df[column].to_numpy(dtype=np.float64).copy()
        col[i] *= factor
        t = t.set_column(t.schema.get_field_index(column), column, pa.array(col))
    md = dict(pq.read_schema(src).metadata)
    md[METADATA_KEY] = json.dumps(meta, sort_keys=True).encode()
    pq.write_table(t.replace_schema_metadata(md), dst)
    return dst


def test_the_metadata_records_the_writers_platform(run):
    p = rm.read_metadata(run)["platform"]
    assert p["libc"] == " ".join(x for x in platform.libc_ver() if x)
    assert p["numpy"] == np.__version__ and p["python"].endswith(platform.python_version())
    assert p["machine"] == platform.machine() and p["core_target"].startswith(platform.machine())
    assert p["rustc"].startswith("rustc ")
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        text = cpuinfo.read_text()
        assert p["cpu_model"] == re.search(r"^model name\s*:\s*(.*)$", text, re.M).group(1).strip()
        flags = re.search(r"^flags\s*:\s*(.*)$", text, re.M).group(1).split()
        assert p["cpu_flags"] == sorted(set(flags)) and "sse2" in p["cpu_flags"]
    # a frame of the file shows it too
    assert rm.read_results(run).attrs["platform"]["cpu_model"] == p["cpu_model"]


def test_cpu_info_from_a_file_and_without_one(tmp_path):
    f = tmp_path / "cpuinfo"
    f.write_text("processor\t: 0\nmodel name\t: Test CPU 9000\nflags\t\t: fpu sse2 avx2 fma\n\nprocessor\t: 1\n")
    assert machine.cpu_info(str(f)) == ("Test CPU 9000", ["avx2", "fma", "fpu", "sse2"])
    model, flags = machine.cpu_info(str(tmp_path / "missing"))
    assert model == (platform.processor() or platform.machine() or "unknown") and flags == []


def test_platform_differences_name_what_differs():
    ours = machine.platform_info()
    assert machine.platform_differences(ours, ours) == [] and machine.platform_differences(None, ours) == []
    theirs = {
        **ours,
        "cpu_model": "Other CPU",
        "cpu_flags": sorted((set(ours["cpu_flags"]) | {"avx512f", "avx512dq"}) - {"fma"}),
        "libc": "glibc 2.17",
        "core_target": "aarch64-unknown-linux-gnu",
    }
    words = machine.platform_differences(theirs, {**ours, "cpu_flags": sorted(set(ours["cpu_flags"]) | {"fma"})})
    text = "; ".join(words)
    assert "CPU model: the file's 'Other CPU'" in text
    assert "the writer's CPU had avx512dq, avx512f, this one has not" in text
    assert "this CPU has fma, the writer's had not" in text
    assert "C library: the file's 'glibc 2.17'" in text and "core target" in text
    assert not any("NumPy" in w or "Python" in w for w in words)


def test_a_rerun_that_differs_names_the_columns_the_size_and_the_platform(run, tmp_path):
    other = {"platform": {"cpu_model": "Other CPU", "cpu_flags": ["avx512f", "fpu", "sse2"], "libc": "glibc 2.17"}}
    bad = _rewrite(run, tmp_path / "other.parquet", meta_update=other, sample=3, column="r_deploy_dps", factor=1.5)
    with pytest.raises(ReplayMismatchError) as e:
        rm.replay(bad, [2, 3])
    msg = str(e.value)
    assert e.value.samples == [3] and e.value.columns == ["r_deploy_dps"]
    assert e.value.differences["r_deploy_dps"] == pytest.approx(1 / 3, rel=1e-12)  # |x - 1.5 x| / 1.5 |x|
    assert "largest relative difference 3.3e-01" in msg and "sample 3: file" in msg
    assert "on another platform" in msg and "CPU model: the file's 'Other CPU'" in msg and "glibc 2.17" in msg
    assert "this version (reentry-mc" in msg and "does not reproduce with this version" not in msg


def test_the_version_is_blamed_only_when_it_differs(run, tmp_path):
    old = _rewrite(
        run, tmp_path / "old.parquet", meta_update={"version": "0.3.0"}, sample=1, column="cs_scale", factor=2
    )
    with pytest.raises(ReplayMismatchError, match=r"written by reentry-mc 0\.3\.0, this is reentry-mc .*: the run"):
        rm.replay(old, 1)
    same = _rewrite(run, tmp_path / "same.parquet", sample=1, column="cs_scale", factor=2)
    with pytest.raises(ReplayMismatchError) as e:
        rm.replay(same, 1)
    assert "on a platform like this one" in str(e.value) and "0.3.0" not in str(e.value)
    # and a file that reproduces is not refused
    assert rm.replay(same, 2).identical


def test_a_0_1_0_file_replays_to_a_few_ulp_and_blames_the_version():
    path = DATA / "reference_v0.1.0_default.parquet"
    with pytest.raises(ReplayMismatchError) as e:
        rm.replay(path, [0, 1, 2, 3])
    msg = str(e.value)
    assert "written by reentry-mc 0.1.0" in msg and "does not reproduce with this version" in msg
    assert "records no platform" not in msg and "on another platform" not in msg  # 0.1.0 recorded none
    assert max(e.value.differences.values()) < 1e-10  # tests/test_reference_rows.py: the measured tolerance
    assert all(c in msg for c in list(e.value.differences)[:3])
