"""Synthetic sessions, recorded sessions and the ablation from Python."""

import json

import numpy as np
import pytest

import ardet


def test_synth_session_equals_the_written_room(tmp_path):
    out = tmp_path / "data"
    dirs = ardet.synth(out, rooms=2, seed=5, frames=8, images=True, width=160, height=120)
    assert [str(d) for d in dirs] == [str(out / "room_00"), str(out / "room_01")]
    read = ardet.read_session(dirs[1])
    mem = ardet.synth_session(5, room=1, frames=8, images=True, width=160, height=120)
    assert len(read) == len(mem) == 8
    assert read.seed == mem.seed and read.dataset is None
    for a, b in zip(read.frames, mem.frames):
        np.testing.assert_allclose(a.world_from_camera, b.world_from_camera, rtol=0, atol=1e-12)
        np.testing.assert_allclose(a.points, b.points, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(a.image, b.image)
    assert read[-1].index == read.frames[-1].index
    with pytest.raises(IndexError):
        read[8]
    # The same seed gives the same session.
    again = ardet.synth_session(5, room=1, frames=8, images=True, width=160, height=120)
    np.testing.assert_array_equal(again[3].image, mem[3].image)


def test_synth_refuses_a_folder_it_did_not_write(tmp_path):
    target = tmp_path / "mine"
    target.mkdir()
    (target / "notes.txt").write_text("keep me")
    with pytest.raises(ardet.ArdetError, match="mine"):
        ardet.synth(target, rooms=1, frames=2)
    assert (target / "notes.txt").read_text() == "keep me"
    with pytest.raises(ardet.ArdetError, match="session.json"):
        ardet.read_session(tmp_path)


def test_ablation_returns_results_json(tmp_path):
    out = tmp_path / "ablation"
    results = ardet.ablation(out, sessions=2, frames=12, seed=1)
    assert results == json.loads((out / "results.json").read_text())
    names = [r["name"] for r in results["rows"]]
    for row in ["SSD", "OC+SSD", "SF+OC+SSD", "OSM+OC+SSD", "ALL"]:
        assert row in names
    all_row = next(r for r in results["rows"] if r["name"] == "ALL")
    assert 0.0 <= all_row["summary"]["AP"] <= 1.0
    with pytest.raises(ardet.InputError, match="detector"):
        ardet.ablation(tmp_path / "x", detector="yolo")


def test_messages_equal_the_clis(ardet_bin, tmp_path):
    from conftest import cli_error

    target = tmp_path / "mine"
    target.mkdir()
    (target / "notes.txt").write_text("keep me")
    with pytest.raises(ardet.ArdetError) as e:
        ardet.synth(target, rooms=1, frames=2)
    assert str(e.value) == cli_error(ardet_bin, "synth", "--rooms", "1", "--frames", "2", "--out", str(target))
    with pytest.raises(ardet.ArdetError) as e:
        ardet.ablation(tmp_path / "x", from_dir=tmp_path / "nowhere")
    assert str(e.value) == cli_error(ardet_bin, "ablation", "--from", str(tmp_path / "nowhere"),
                                     "--out", str(tmp_path / "x"))
