"""The real labelled recordings (mOSD): the compact copy loads, and it gives the originals back."""

import json
from pathlib import Path

import numpy as np
import pytest

from repro import paths
from repro.data import mosd
from repro.io import ScanFormatError

ORIGINALS = paths.ROOT.parent / "shared" / "data" / "mosd"


def test_every_scene_of_both_splits_is_there_and_loads():
    learn, test = mosd.scenes("learn"), mosd.scenes("test")
    assert len(learn) == 45 and len(test) == 49
    for name in learn + test:
        scan = mosd.load(name)
        lab = scan.meta["mosd_label"]
        assert lab.shape == scan.points.shape[:-1]
        assert scan.meta["group"] in {g for _, _, g in mosd.GROUPS[mosd.parse_name(name)[0]]}
        valid = scan.valid
        assert (lab[valid] >= 1).all()                          # 1-9 the table, 20+ objects
        assert (lab[~valid] == 0).all() or name == "test63"     # test63 labels its invalid points 101
        assert ((scan.labels["object_id"] >= 0) == ((lab >= 20) & valid)).all()
    assert not mosd.load("test43").organized and mosd.load("test0").points.shape == (480, 640, 3)


def test_the_build_checked_every_scene_against_its_original():
    checks = json.loads((mosd.data_folder() / "checks.json").read_text())
    assert len(checks) == 94
    assert all(c["labels_equal"] and c["max_error_m"] <= mosd.MAX_ERROR_M for c in checks)
    assert sum(c["bytes"] for c in checks) < 15e6


@pytest.mark.skipif(not (ORIGINALS / "test56.pcd").is_file(), reason="the mOSD originals are not on this machine")
@pytest.mark.parametrize("name", ["test0", "test56"])
def test_compact_copy_gives_the_original_back(tmp_path, name):
    record = mosd.read_pcd(ORIGINALS / f"{name}.pcd")
    check = mosd.write_compact(record, tmp_path / f"{name}.npz")
    assert check["labels_equal"] and check["max_error_m"] < 2e-7
    a, b = mosd.load(tmp_path / f"{name}.npz"), mosd.load(name)
    assert np.array_equal(a.points, b.points, equal_nan=True)


def test_groups_follow_the_database_description():
    assert mosd.group("test0") == "boxes" and mosd.group("test16") == "stacked boxes"
    assert mosd.group("test43") == "mixed" and mosd.group("test64") == "complex"
    assert mosd.group("learn44") == "cylindric"
    with pytest.raises(ValueError, match="no such scene"):
        mosd.group("learn45")
    with pytest.raises(ValueError, match="not an mOSD scene name"):
        mosd.parse_name("train3")


def test_missing_or_foreign_files_are_one_clear_error(tmp_path):
    with pytest.raises(ScanFormatError, match="no such file"):
        mosd.load("test2")                                    # kept back: not in the copy
    bad = tmp_path / "x.npz"
    bad.write_bytes(b"junk")
    with pytest.raises(ScanFormatError, match="not a compact mOSD scene"):
        mosd.load(bad)
    with pytest.raises(ScanFormatError):
        mosd.read_pcd(paths.data_dir() / "real" / "table_scene_mug_stereo_textured.pcd")   # no label field
