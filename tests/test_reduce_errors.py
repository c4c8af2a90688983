"""Bad DEM output: missing, truncated or corrupted dumps, missing columns, bad settings."""

import json

import numpy as np
import pytest

from _reduce_data import frame, layer, write_run
from pysegregate.cli import main
from pysegregate.reduce import ChuteDumpReader, ChuteProfiles, DumpFileError, reduce_run
from pysegregate.scene import SceneError


def layers():
    return [layer(1.5 * (k + 0.5), 1 + k % 2) for k in range(4)]


@pytest.fixture
def run(tmp_path):
    """A run of two dump files with three frames each (steps 0 ... 500)."""
    return write_run(tmp_path / "dem", [frame(layers(), vx=float(k)) for k in range(6)], files=2)


def test_truncated_dump_names_file_and_last_good_frame(run):
    dump = run / "flow.1.dump"
    text = dump.read_text()
    dump.write_text(text[: int(0.8 * len(text))])  # the last frame is cut short
    with pytest.raises(DumpFileError) as err:
        reduce_run(run)
    message = str(err.value)
    assert str(dump) in message and "frame 2 is unreadable" in message
    assert "last good frame 1, step 400" in message and "5 good frame(s)" in message and "keep_good_frames" in message
    kept = reduce_run(run, {"keep_good_frames": True})
    np.testing.assert_allclose(kept.time.values, [0, 1, 2, 3, 4])
    assert "flow.1.dump from frame 2 on" in kept.attrs["incomplete"]


def test_corrupted_line_in_the_first_file(run, capsys):
    dump = run / "flow.0.dump"
    lines = dump.read_text().splitlines(keepends=True)
    frame_lines = len(lines) // 3
    lines[frame_lines + 20] = "17 1 0.5 garbage\n"  # an atom line of frame 1
    dump.write_text("".join(lines))
    with pytest.raises(DumpFileError, match=r"frame 1 is unreadable.*last good frame 0, step 0.*later file\(s\)"):
        reduce_run(run)
    kept = reduce_run(run, {"keep_good_frames": True})
    assert kept.sizes["time"] == 1 and "flow.1.dump" in kept.attrs["incomplete"]
    assert main(["reduce", str(run), "-o", str(run / "f.nc")]) == 1
    assert "frame 1 is unreadable" in capsys.readouterr().err and not (run / "f.nc").exists()


def test_empty_file_left_by_a_crash(tmp_path):
    run = write_run(tmp_path / "dem", [frame(layers(), vx=float(k)) for k in range(4)], files=4)  # one frame per file
    (run / "flow.2.dump").write_text("")
    with pytest.raises(DumpFileError, match=r"flow.2.dump: frame 0 is unreadable.*2 good frame\(s\)"):
        reduce_run(run)
    np.testing.assert_allclose(reduce_run(run, {"keep_good_frames": True}).time.values, [0, 1])


def test_file_shorter_than_one_frame(run):
    dump = run / "flow.0.dump"
    dump.write_text(dump.read_text()[:300])
    with pytest.raises(DumpFileError, match=r"flow.0.dump: frame 0 is unreadable.*no frame of it is readable"):
        reduce_run(run, {"keep_good_frames": True})


def test_missing_dump_and_metadata(run, tmp_path):
    (run / "flow.1.dump").unlink()
    with pytest.raises(FileNotFoundError, match="flow.1.dump"):
        reduce_run(run)
    with pytest.raises(FileNotFoundError, match="metadata.json"):
        reduce_run(tmp_path / "nowhere")


def test_metadata_counts_must_match_the_dump(run):
    meta = json.loads((run / "metadata.json").read_text())
    meta["counts"]["2"] += 1
    (run / "metadata.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="grains of type 2, metadata.json 'counts' says"):
        reduce_run(run)


def test_metadata_lacking_a_key(run):
    meta = json.loads((run / "metadata.json").read_text())
    del meta["base_top"]
    (run / "metadata.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="base_top"):
        reduce_run(run)


def test_missing_radius_column_says_where_it_comes_from(tmp_path):
    fr = frame(layers())
    del fr["radius"]
    with pytest.raises(ValueError, match=r"lacks the column 'radius'.*pysegregate dem"):
        reduce_run(write_run(tmp_path, [fr]))


def test_required_stress_missing_names_the_scene_setting(run):
    with pytest.raises(ValueError, match=r"'c_stress\[1\]'.*dem\.stress: true"):
        reduce_run(run, {"stress": True})


@pytest.mark.parametrize("settings, key", [({"bin_width": 0.0}, "reduce.bin_width"), ({"colour": 1}, "colour"),
                                           ({"y_max": 0.5}, "reduce.y_max")])
def test_bad_settings_name_the_key(run, settings, key):
    with pytest.raises(SceneError, match=key):
        reduce_run(run, settings)


def test_analysis_on_a_reader_without_the_extra_columns(run):
    reader = ChuteDumpReader(str(run / "flow.0.dump"), additional_columns=["z"], dt=0.01)
    with pytest.raises(ValueError, match=r"additional_columns=\['z', 'radius'\]; missing \['radius'\]"):
        ChuteProfiles(reader, [0.0, 1.0, 2.0], np.zeros(reader.n_atoms, int), [1.0, 1.0], 0.0, 0, 0.01)
