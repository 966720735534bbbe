"""The engine's measuring scripts: ``engine_profile.py`` gives each perf sample to the right
compiled function; ``engine_side_by_side.py`` refuses a result from another tree's package."""

import importlib.util
import sys
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"


def _script(name="engine_profile"):
    sys.path.insert(0, str(SCRIPTS))
    try:
        spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(SCRIPTS))
    return module


def test_samples_go_to_the_nearest_entry_below():
    attribute = _script().attribute
    addresses = {"_ZN6conevo4task6engine5senseB3v12": 0x1000,
                 "_ZN6conevo4task6engine4gripB3v13": 0x2000}
    samples = [(0x1000, "[unknown]"), (0x1fff, "[unknown]"), (0x2004, ""),
               (0x0fff, "[unknown]"), (0x5000, "__memset_avx2")]
    counts = attribute(samples, addresses)
    assert counts == {"conevo.task.engine.sense": 2, "conevo.task.engine.grip": 1,
                      "(unknown)": 1, "(native) __memset_avx2": 1}


def test_side_by_side_refuses_a_child_that_imported_another_tree(tmp_path):
    checked = _script("engine_side_by_side")._checked
    tree = tmp_path / "before"
    mine = '{"wall_s": 1.0, "package": "%s"}' % (tree / "conevo" / "__init__.py")
    assert checked(str(tree), mine)["wall_s"] == 1.0
    other = '{"wall_s": 1.0, "package": "%s"}' % (tmp_path / "after" / "conevo" / "__init__.py")
    with pytest.raises(SystemExit, match="imported"):
        checked(str(tree), other)


def test_the_graph_kernel_probe_checks_its_loop_against_the_engine(capsys, monkeypatch):
    """The probe times only after its two-graph loop gave every node the engine kernel's
    value on every pair it times, bit for bit; it reports each round's three timings."""
    import json

    probe = _script("graph_kernel_probe")
    fixture = SCRIPTS.parent / "docs/results/engine-fixtures/x25-env06-neat-gen500"
    monkeypatch.setattr(sys, "argv", ["probe", str(fixture), "--graphs", "4", "--steps", "5",
                                      "--rounds", "1", "--json"])
    probe.main()
    report = json.loads(capsys.readouterr().out)
    assert report["graphs"] == 4 and len(report["rounds"]) == 1
    assert all(v > 0 for v in report["rounds"][0].values())


def test_reevaluate_runs_confirms_committed_runs_and_names_an_edited_one(tmp_path, capsys,
                                                                         monkeypatch):
    """Two committed runs (one per method) give their final.json bit for bit; a copy whose
    final.json was changed in its last digit is named with the result that differs."""
    import json
    import shutil

    script = _script("reevaluate_runs")
    runs = SCRIPTS.parent / "docs/results/paper-minimal/x1/runs"
    for name in ("env06-cone2-run00", "env06-neat-run00"):
        shutil.copytree(runs / name, tmp_path / "good" / name)
    monkeypatch.setattr(sys, "argv", ["reevaluate", str(tmp_path / "good")])
    with pytest.raises(SystemExit) as exit_:
        script.main()
    assert exit_.value.code == 0
    assert "2 of 2 runs give their final.json bit for bit" in capsys.readouterr().out
    edited = tmp_path / "bad" / "env06-neat-run00"
    shutil.copytree(runs / "env06-neat-run00", edited)
    final = json.loads((edited / "final.json").read_text())
    final["team_fitness"] += 1e-12
    (edited / "final.json").write_text(json.dumps(final))
    monkeypatch.setattr(sys, "argv", ["reevaluate", str(tmp_path / "bad")])
    with pytest.raises(SystemExit) as exit_:
        script.main()
    assert exit_.value.code == 1
    assert "differs in team_fitness" in capsys.readouterr().out
