"""The read-only metadata of a results frame (reentry_mc.frozen): the same content as the
plain dicts and lists it replaces, no change possible, and copies that are the object itself,
so that pandas' deep copy of ``df.attrs`` into every derived frame and Series costs nothing."""

import copy
import json
import pickle

import pytest

import reentry_mc as rm
from reentry_mc.frozen import READ_ONLY, FrozenDict, FrozenList, freeze, thaw
from reentry_mc.results import read_results

META = {
    "seed": 3,
    "vehicle": {"name": "paper", "mass": {"mass_kg": 20.0}},
    "nominal": {"history": {"t_s": [0.0, 0.5, 1.0], "r_dps": [1.0, float("nan"), 2.0]}, "summary": None},
    "pair": (1, [2, 3]),
    "input_columns": ["cg_dy_m", "clp"],
    "rows": [{"a": [1.0]}, [2.0], 3.0],
}


def test_a_frozen_value_equals_the_plain_one_and_serializes_the_same():
    f = freeze(META)
    assert isinstance(f, FrozenDict) and isinstance(f["vehicle"]["mass"], FrozenDict)
    assert isinstance(f["nominal"]["history"]["t_s"], FrozenList) and isinstance(f["pair"][1], FrozenList)
    assert (
        isinstance(f["rows"][0], FrozenDict)
        and isinstance(f["rows"][0]["a"], FrozenList)
        and isinstance(f["rows"][1], FrozenList)
    )
    assert isinstance(f, dict) and isinstance(f["input_columns"], list)
    assert json.dumps(f, sort_keys=True) == json.dumps(META, sort_keys=True)
    assert f["vehicle"] == META["vehicle"] and f["input_columns"] == ["cg_dy_m", "clp"]
    back = pickle.loads(pickle.dumps(f))
    assert json.dumps(back, sort_keys=True) == json.dumps(META, sort_keys=True)
    assert isinstance(back["nominal"]["history"]["t_s"], FrozenList)
    assert freeze(f) is f


def test_copies_of_a_frozen_value_are_the_value_and_thaw_gives_a_plain_one():
    f = freeze(META)
    assert copy.deepcopy(f) is f and copy.copy(f) is f
    assert copy.deepcopy(f["nominal"]["history"]["t_s"]) is f["nominal"]["history"]["t_s"]
    t = thaw(f)
    assert type(t) is dict and type(t["nominal"]["history"]["t_s"]) is list and type(t["pair"][1]) is list
    t["vehicle"]["mass"]["mass_kg"] = 1.0
    t["input_columns"].append("cnr")
    assert f["vehicle"]["mass"]["mass_kg"] == 20.0 and f["input_columns"] == ["cg_dy_m", "clp"]


@pytest.mark.parametrize(
    "change",
    [
        lambda f: f.__setitem__("seed", 1),
        lambda f: f.__delitem__("seed"),
        lambda f: f.update(seed=1),
        lambda f: f.pop("seed"),
        lambda f: f.popitem(),
        lambda f: f.setdefault("x", 1),
        lambda f: f.clear(),
        lambda f: f["vehicle"]["mass"].__setitem__("mass_kg", 1.0),
        lambda f: f["input_columns"].append("cnr"),
        lambda f: f["input_columns"].__setitem__(0, "x"),
        lambda f: f["input_columns"].extend(["x"]),
        lambda f: f["input_columns"].insert(0, "x"),
        lambda f: f["input_columns"].sort(),
        lambda f: f["input_columns"].pop(),
        lambda f: f["input_columns"].remove("clp"),
        lambda f: f["input_columns"].reverse(),
        lambda f: f["input_columns"].clear(),
        lambda f: f["input_columns"].__delitem__(0),
        lambda f: f["input_columns"].__iadd__(["x"]),
        lambda f: f.__ior__({"x": 1}),
        lambda f: f["rows"][0]["a"].append(2.0),
        lambda f: f["rows"][0].__setitem__("b", 1),
    ],
)
def test_a_frozen_value_cannot_change_and_the_error_says_how_to_get_a_copy(change):
    f = freeze(META)
    with pytest.raises(TypeError, match="read-only.*thaw"):
        change(f)
    assert json.dumps(f, sort_keys=True) == json.dumps(META, sort_keys=True)
    assert "thaw" in READ_ONLY


def test_a_results_frames_metadata_is_not_copied_into_its_columns(tmp_path):
    # pandas deep-copies attrs into every Series taken from a frame: with plain dicts each
    # column would carry its own copy of the nominal history; frozen, the same object
    path = tmp_path / "runs.parquet"
    ran = rm.run_dispersions(n=4, seed=1, out=str(path), progress=False)
    assert json.dumps(read_results(path).attrs, sort_keys=True) == json.dumps(thaw(ran.attrs), sort_keys=True)
    for df in (ran, read_results(path)):
        assert isinstance(df.attrs["nominal"], FrozenDict) and isinstance(df.attrs["vehicle"], FrozenDict)
        col = df["r_deploy_dps"].abs()
        assert col.attrs["nominal"] is df.attrs["nominal"] and col.attrs["dispersions"] is df.attrs["dispersions"]
        assert df.head(2).attrs["vehicle"] is df.attrs["vehicle"]
        with pytest.raises(TypeError, match="read-only"):
            df.attrs["vehicle"]["name"] = "other"
        df.attrs["note"] = "a key of one's own"  # the top level stays a plain dict
