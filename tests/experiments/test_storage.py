"""Safe files: atomic writes, checksums, damaged files named, no pickles."""

import numpy as np
import pytest

from conevo.experiments.teamfile import load_team, save_team
from conevo.storage import load_json, load_npz, save_json, save_npz
from conevo.task.params import TaskParams


def test_npz_round_trip_and_damage_detection(tmp_path):
    path = tmp_path / "a.npz"
    save_npz(path, {"x": np.arange(5), "name": np.array("text")})
    back = load_npz(path)
    assert back["x"].tolist() == [0, 1, 2, 3, 4] and str(back["name"]) == "text"
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="damaged file .*a.npz"):
        load_npz(path)
    assert not list(tmp_path.glob(".*.tmp"))  # no temporary left behind


def test_written_files_get_the_usual_mode(tmp_path):
    import os
    umask = os.umask(0)
    os.umask(umask)
    path = save_json(tmp_path / "m.json", {})
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


def test_npz_refuses_objects(tmp_path):
    with pytest.raises(ValueError, match="pickling"):
        save_npz(tmp_path / "o.npz", {"o": np.array([{"a": 1}], dtype=object)})


def test_json_damage_is_named(tmp_path):
    path = tmp_path / "r.json"
    save_json(path, {"a": [1, 2]})
    assert load_json(path) == {"a": [1, 2]}
    path.write_text('{"a": [1,')
    with pytest.raises(ValueError, match="damaged file .*r.json"):
        load_json(path)


def test_team_file_round_trip(tmp_path):
    params = TaskParams(walls="torus", hidden_bias=True)
    layout = params.network_layout()
    nets = layout.assemble(np.random.default_rng(0).uniform(-1, 1, (3, 10, layout.neuron_genes)))
    save_team(tmp_path / "t.npz", nets, np.array([2, 0, 1]), params)
    team = load_team(tmp_path / "t.npz")
    assert team.params == params and team.rows.tolist() == [2, 0, 1]
    assert (team.nets.w_in == nets.w_in).all()
    assert team.rows_for(2).tolist() == [2, 0]
    with pytest.raises(ValueError, match="holds 3 robots"):
        team.rows_for(4)
