"""The report: every file on a real smoke study; verdicts on synthetic studies with known
answers; the analysis layer imports nothing of the engine."""

import csv
import json
import re
import subprocess
import sys

import numpy as np
import pytest

from conevo.analysis.loading import load_study
from conevo.analysis.report import (
    INCONCLUSIVE,
    NOT_REPRODUCED,
    OUTPUTS,
    REPRODUCED,
    STATS_COLUMNS,
    env_list,
    write_report,
)
from conevo.storage import sealed, without_seal

VERDICT_WORDS = (REPRODUCED, NOT_REPRODUCED, INCONCLUSIVE)


def save_json(path, obj, files=()):
    """Plain writes: the hand-made studies hold hundreds of files, fsync would be slow; each
    record sealed (with ``files``) as conevo seals it."""
    path.write_text(json.dumps(sealed(obj, path.parent, files)))


def verdicts(report_md: str) -> dict[str, list[str]]:
    """Claim -> the verdict words in its row of the verdicts table."""
    found = {}
    for line in report_md.splitlines():
        m = re.match(r"\| (C[1-5]) \| [^|]+ \| ([^|]+) \|", line)
        if m:
            cell = m.group(2)
            found[m.group(1)] = [w for w in VERDICT_WORDS if f"**{w}**" in cell]
    return found


def write_run(folder, env, method, index, fitness, team, grips, switches, control=None,
              generations=6, coop=None, lifetimes=4):
    """A finished run as the experiment layer writes it (only the fields the report reads),
    the same grips in each of ``lifetimes`` evaluation lifetimes; ``coop`` cooperative joins
    per lifetime (None: a run that did not record cooperation)."""
    robots = len(grips)
    final = {"method": method, "env": env, "seed": index, "team_fitness": fitness,
             "team_size": team, "populations": team, "evaluations": 600 * generations,
             "robot_steps": 600 * generations * 3 * 1000 * team, "wall_s": 1.5,
             "eval_lifetimes": lifetimes, "grips": [grips] * lifetimes,
             "switches": [switches] * lifetimes,
             "hold_steps": [[[10 * g for g in robot] for robot in grips]] * lifetimes}
    if coop is not None:
        final.update(cooperative_joins=coop, co_hold_steps=40.0 * coop,
                     cooperative_fitness=min(fitness, 0.05 * coop))
    assert robots == team
    save_json(folder / "config.json", {"config": {"task": {"iterations": 1000}},
                                       "git_commit": "abc1234def5678"})
    rows = ["generation,best_team_fitness,team_size,team_trials,robot_steps"]
    for g in range(1, generations + 1):
        rows.append(f"{g},{fitness * g / generations},{min(team, g)},{600 * g},{g * 1000}")
    (folder / "metrics.csv").write_text("\n".join(rows) + "\n")
    save_json(folder / "final.json", final, ("config.json", "metrics.csv"))
    if control is not None:
        save_json(folder / "homogeneous.json", {"team_fitness": control, "team_size": team})


def cooperating(env, method):
    """Cooperative joins per lifetime of the synthetic teams: none where none is needed."""
    return 0.0 if env == 1 else 2.0


def synthetic_study(root, cone2, neat, control, runs=5, envs=range(1, 11), coop=cooperating):
    """A study folder by hand: ``cone2(env)``, ``neat(env)``, ``control(env)`` give the mean
    fitness, ``coop(env, method)`` the mean cooperative joins per lifetime (None: cooperation
    not recorded); CONE-2 teams are A/B/C specialists (10 robots, 3 in env 1), NEAT teams
    switch at every grip."""
    root.mkdir()
    rng = np.random.default_rng(0)
    planned, result_rows = [], []
    for env in envs:
        for method in ("cone2", "neat"):
            for r in range(runs):
                name = f"env{env:02d}-{method}-run{r:02d}"
                folder = root / "runs" / name
                folder.mkdir(parents=True)
                planned.append({"env": env, "method": method, "run": r, "seed": r,
                                "folder": f"/elsewhere/{name}"})
                noise = float(rng.normal(0, 0.02))
                joins = coop(env, method)
                joins = None if joins is None else max(0.0, joins + (r % 3 - 1) * 0.5 * joins)
                if method == "cone2":
                    team = 3 if env == 1 else 10
                    grips = [[3 if k == i % 3 else 0 for k in range(3)] for i in range(team)]
                    write_run(folder, env, method, r, cone2(env) + noise, team, grips,
                              [0] * team, control=control(env) + float(rng.normal(0, 0.02)),
                              coop=joins)
                    fitness = cone2(env) + noise
                else:
                    write_run(folder, env, method, r, neat(env) + noise, 10, [[2, 2, 2]] * 10,
                              [5] * 10, coop=joins)
                    fitness = neat(env) + noise
                result_rows.append({"env": env, "method": method, "run": r,
                                    "team_fitness": repr(fitness)})
    save_json(root / "study.json", {"profile": {"name": "synthetic", "run": {
        "generations": 6, "team_trials_per_generation": 600, "lifetimes": 3,
        "eval_lifetimes": 1, "max_robots": 10}, "task": {"model": "literal"},
        "cone2": {"max_populations": 10}, "neat": {}}, "seed": 0, "runs": planned})
    with open(root / "results.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["env", "method", "run", "team_fitness"])
        writer.writeheader()
        writer.writerows(result_rows)
    (root / "controls").mkdir()
    recorded = coop(1, "cone2") is not None
    for env in envs:
        floor = {"team_fitness": 0.01, "teams": 20,
                 "team_fitness_per_team": [0.0] * 10 + [0.02] * 10}
        if recorded:
            floor["cooperative_joins_per_team"] = [0.0] * 19 + [0.5]
        save_json(root / "controls" / f"floor_env{env:02d}.json", floor)
        save_json(root / "controls" / f"ceiling_env{env:02d}.json",
                  {"team_fitness": 1.0, "solo_ceiling": 1.0 if env == 1 else 0.15})
    return root


def paper_like(root, coop=cooperating):
    return synthetic_study(root, cone2=lambda e: 0.35 if e == 1 else 0.7,
                           neat=lambda e: 0.6 if e == 1 else 0.25,
                           control=lambda e: 0.35 if e == 1 else 0.25, coop=coop)


@pytest.mark.slow
def test_a_study_like_the_paper_reproduces_every_claim(tmp_path):
    study = paper_like(tmp_path / "study")
    report = write_report(study, tmp_path / "report")
    assert [f.name for f in report.files] == list(OUTPUTS)
    assert [c.verdict for c in report.claims] == [REPRODUCED] * 5
    text = (tmp_path / "report" / "report.md").read_text()
    assert verdicts(text) == {f"C{i}": [REPRODUCED] for i in range(1, 6)}
    assert "| generations | 500 | 6 | 83.3x fewer |" in text
    with open(tmp_path / "report" / "stats.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == STATS_COLUMNS and len(rows) == 30
    c1 = [r for r in rows if r["comparison"] == "cone2_vs_neat" and r["env"] == "6"][0]
    assert float(c1["p_value"]) < 0.05 and float(c1["ci_low"]) > 0


@pytest.mark.slow
def test_where_neither_method_cooperates_the_cooperation_claims_are_undecided(tmp_path):
    # CONE-2 far fitter than NEAT in envs 2-10, but only from solo joins: no verdict on C1
    study = paper_like(tmp_path / "study", coop=lambda env, method: 0.0)
    report = write_report(study, tmp_path / "report")
    found = {c.key: c.verdict for c in report.claims}
    assert found["C1"] == INCONCLUSIVE and found["C4"] == INCONCLUSIVE
    assert found["C5"] == INCONCLUSIVE and found["C2"] == REPRODUCED
    text = (tmp_path / "report" / "report.md").read_text()
    assert "Neither method cooperated in environment(s) 2-10" in text
    assert text.count("undecided: neither method cooperated") >= 9 * 3
    assert "| 6 | CONE-2 | 5 | 0.00 (0.00) | 0.03 | 0.835 | no |" in text


def test_one_cooperating_method_is_enough_to_judge(tmp_path):
    study = paper_like(tmp_path / "study",
                            coop=lambda env, method: 2.0 if method == "cone2" else 0.0)
    report = write_report(study, tmp_path / "report")
    assert [c.verdict for c in report.claims] == [REPRODUCED] * 5
    text = (tmp_path / "report" / "report.md").read_text()
    assert "Neither method cooperated" not in text
    assert "| 6 | CONE-2 | 5 | 1.80 (0.84) | 0.03 | 0.004 | yes |" in text


@pytest.mark.slow
def test_a_study_without_cooperation_records_is_reported_and_says_so(tmp_path, conevo):
    study = paper_like(tmp_path / "study", coop=lambda env, method: None)
    code, out, err = conevo("report", study, "--out", tmp_path / "report")
    assert code == 0, err
    text = (tmp_path / "report" / "report.md").read_text()
    assert "did not record cooperation" in text
    assert "undecided: cooperation not recorded" in text
    assert verdicts(text)["C2"] == [REPRODUCED] and verdicts(text)["C1"] == [INCONCLUSIVE]



@pytest.mark.slow
def test_neat_winning_everywhere_is_not_reproduced(tmp_path):
    study = synthetic_study(tmp_path / "study", cone2=lambda e: 0.2, neat=lambda e: 0.6,
                            control=lambda e: 0.2)
    write_report(study, tmp_path / "report")
    found = verdicts((tmp_path / "report" / "report.md").read_text())
    assert found["C1"] == [NOT_REPRODUCED] and found["C2"] == [REPRODUCED]


def test_teams_at_the_floor_are_inconclusive(tmp_path):
    study = synthetic_study(tmp_path / "study", cone2=lambda e: 0.0, neat=lambda e: 0.0,
                            control=lambda e: 0.0, runs=3)
    report = write_report(study, tmp_path / "report")
    assert [c.verdict for c in report.claims] == [INCONCLUSIVE] * 5
    assert "both at the random floor" in report.files[0].read_text()


def test_missing_environments_make_a_claim_inconclusive(tmp_path):
    study = synthetic_study(tmp_path / "study", cone2=lambda e: 0.7, neat=lambda e: 0.25,
                            control=lambda e: 0.25, envs=(1, 2, 3))
    write_report(study, tmp_path / "report")
    text = (tmp_path / "report" / "report.md").read_text()
    assert verdicts(text)["C1"] == [INCONCLUSIVE] and "4-10: not run" in text


@pytest.mark.slow
def test_the_report_of_a_smoke_study(tmp_path):
    from conevo.experiments.config import load_profile
    from conevo.experiments.executors import SerialExecutor
    from conevo.experiments.study import Study

    Study(load_profile("smoke"), [1, 2], ["cone2", "neat"], 2, 0,
          tmp_path / "study").execute(SerialExecutor())
    write_report(tmp_path / "study", tmp_path / "report")
    for name in OUTPUTS:
        assert (tmp_path / "report" / name).stat().st_size > 0, name
    text = (tmp_path / "report" / "report.md").read_text()
    found = verdicts(text)
    assert sorted(found) == [f"C{i}" for i in range(1, 6)]
    assert all(len(words) == 1 for words in found.values()), found
    assert "Profile `smoke`" in text and "model reading `literal`" in text
    # its lifetimes of 60 iterations are too short for the script, and the report says so
    assert "the scripted ceiling lies below the solo ceiling in environments 1-2" in text


@pytest.mark.slow
def test_a_damaged_input_writes_nothing(tmp_path):
    study = paper_like(tmp_path / "study")
    write_report(study, tmp_path / "report")
    before = (tmp_path / "report" / "report.md").read_text()
    (study / "runs" / "env03-neat-run01" / "final.json").write_text("{not json")
    with pytest.raises(ValueError, match="env03-neat-run01"):
        write_report(study, tmp_path / "report")
    assert (tmp_path / "report" / "report.md").read_text() == before


def test_results_and_finals_must_agree(tmp_path):
    study = paper_like(tmp_path / "study")
    path = study / "runs" / "env02-cone2-run00" / "final.json"
    final = without_seal(json.loads(path.read_text()))
    save_json(path, {**final, "team_fitness": final["team_fitness"] + 0.5},
              ("config.json", "metrics.csv"))
    with pytest.raises(ValueError, match="disagree"):
        load_study(study)


def test_env_list():
    assert env_list([1, 2, 3, 5, 7, 8]) == "1-3, 5, 7-8" and env_list([]) == "none"


def test_analysis_imports_nothing_of_the_engine():
    code = ("import importlib, json, pkgutil, sys, conevo.analysis as a\n"
            "for m in pkgutil.iter_modules(a.__path__):\n"
            "    importlib.import_module('conevo.analysis.' + m.name)\n"
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith('conevo.'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    loaded = json.loads(out)
    assert "conevo.analysis.report" in loaded and "conevo.analysis.readings" in loaded
    assert not [m for m in loaded if m.split(".")[1] in
                ("task", "algorithms", "experiments", "networks")], loaded


def test_the_paper_protocol_matches_the_paper_profile():
    from conevo.analysis.report import PAPER_PROTOCOL
    from conevo.experiments.config import load_profile

    profile = load_profile("paper")
    for label, value, section, key in PAPER_PROTOCOL:
        if section in ("run", "task", "cone2"):
            assert profile[section].get(key, value) == value, label


@pytest.mark.slow
def test_the_report_names_the_settings_of_a_fair_comparison(tmp_path):
    study = paper_like(tmp_path / "study")
    record = json.loads((study / "study.json").read_text())
    write_report(study, tmp_path / "plain")
    plain = (tmp_path / "plain" / "report.md").read_text()
    assert "each method keeps its own unit: slope 1.0 for CONE-2, 4.9 for NEAT" in plain
    assert "CONE-2 elitism off" in plain and "the best single team trial" in plain
    record["profile"]["task"].update(sigmoid_slope=4.9, hidden_bias=True)
    record["profile"]["cone2"].update(keep_elites=True)
    record["profile"]["run"].update(reeval_lifetimes=2)
    save_json(study / "study.json", without_seal(record))
    write_report(study, tmp_path / "fair")
    fair = (tmp_path / "fair" / "report.md").read_text()
    assert "every unit of both methods has slope 4.9; CONE-2's networks have hidden biases" in fair
    assert "CONE-2 elitism on" in fair
    assert "the best mean over 2 fresh lifetimes of each generation's best team" in fair


@pytest.mark.slow
def test_the_report_names_the_commit_that_wrote_it_and_those_of_the_runs(tmp_path):
    from conevo import __version__
    from conevo.source import git_commit

    study = paper_like(tmp_path / "study")
    config = study / "runs" / "env04-neat-run02" / "config.json"
    save_json(config, {**without_seal(json.loads(config.read_text())),
                       "git_commit": "fedcba98765432"})
    final = config.parent / "final.json"
    save_json(final, without_seal(json.loads(final.read_text())), ("config.json", "metrics.csv"))
    text = write_report(study, tmp_path / "report").files[0].read_text()
    here = git_commit()
    writer = f"at commit {here[:10]}" if here else "(not run from a git checkout)"
    assert f"This report was written by conevo {__version__} {writer}" in text
    assert "whose runs were computed at abc1234def (99 runs), fedcba9876 (1 run)." in text


@pytest.mark.slow
def test_each_method_is_tested_against_the_random_floor(tmp_path):
    study = synthetic_study(tmp_path / "study", cone2=lambda e: 0.3 if e == 6 else 0.01,
                            neat=lambda e: 0.4, control=lambda e: 0.0, runs=4)
    report = write_report(study, tmp_path / "report")
    above = {(t.env, t.method) for t in report.floors if t.above}
    assert above == {(6, "cone2"), *((env, "neat") for env in range(1, 11))}
    text = report.files[0].read_text()
    assert ("Above the floor: CONE-2 in 1 of 10 environments (6); NEAT in 10 of 10 "
            "environments (1-10).") in text
    assert re.search(r"\| 6 \| CONE-2 \| 4 \| 0\.3\d\d \(0\.\d+\) \| 0\.010 \| < 0\.001 \| yes \|",
                     text)


@pytest.mark.slow
def test_every_reference_line_of_figure_4_says_what_it_is(tmp_path):
    from conevo.analysis.figures import reference_labels, scripted_below_solo

    study = paper_like(tmp_path / "study")
    text = write_report(study, tmp_path / "report").files[0].read_text()
    assert "lies below the solo ceiling" not in text
    save_json(study / "controls" / "ceiling_env03.json",
              {"team_fitness": 0.1, "solo_ceiling": 0.15, "lifetimes": 2})
    loaded = load_study(study)
    assert scripted_below_solo(loaded) == [3]
    labels = reference_labels(loaded)
    assert labels["floor"] == "random floor (measured: 20 random teams)"
    # the study's evaluation lifetimes, each of its runs' iterations
    assert labels["scripted"] == ("scripted ceiling (measured: a scripted team, 1 lifetime of "
                                  "1000 iterations)")
    assert "computed" in labels["solo"]
    text = write_report(study, tmp_path / "report").files[0].read_text()
    assert "the scripted ceiling lies below the solo ceiling in environment 3" in text
    assert labels["scripted"] in text and labels["solo"] in text


def test_the_c1_table_says_where_cone2_ended_short_of_ten_robots(tmp_path):
    study = paper_like(tmp_path / "study")
    for run in (study / "runs").glob("env06-cone2-run*"):
        final = run / "final.json"
        record = without_seal(json.loads(final.read_text()))
        save_json(final, {**record, "populations": 7}, ("config.json", "metrics.csv"))
    text = write_report(study, tmp_path / "report").files[0].read_text()
    c1 = text.split("### C1")[1].split("### C2")[0]
    assert "CONE-2 robots at the end (median)" in c1
    assert re.search(r"\n\| 6 \|[^\n]*\| 7 \(short of 10\) \|", c1)
    assert re.search(r"\n\| 5 \|[^\n]*\| 10 \|", c1)
