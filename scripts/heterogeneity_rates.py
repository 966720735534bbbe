"""How often the heterogeneity test (decisions P8) calls a team heterogeneous, on teams whose
answer is known: teams of clones and scripted teams of alike robots (it should, at its 5 %
level), and scripted teams of true specialists (it should, nearly always)::

    python scripts/heterogeneity_rates.py --out docs/results/heterogeneity

Teams of clones: every fittest NEAT team (10 clones of one genome) and every homogeneous
control (one CONE-2 controller cloned) of the budget ladder and the two cooperation sweeps
(:data:`STUDIES`, under ``docs/results/``) that gripped at all, with the grips of its
evaluation lifetimes. Scripted teams: the privileged team of ``conevo.task.scripted`` under
the ``plausible`` reading, 10 robots, 10 lifetimes of
3000 iterations, in environments 1-10, seeds 0-1 (``random_order``: alike robots;
``specialties``: each robot keeps to one of its environment's block types, half the team per
type, 7 B and 3 C where the schema has eight B-B joins that need three B holders). The fittest
CONE-2 teams are tested beside them, for the answer the labels of Table IV are after. Writes
``teams.csv`` (one row per team) and ``rates.csv`` (one per kind).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
from pathlib import Path

import numpy as np

from conevo.analysis.heterogeneity import ALPHA, homogeneity_test
from conevo.analysis.specialization import is_heterogeneous, team_behaviour
from conevo.storage import atomic_write
from conevo.task.environments import get_environment
from conevo.task.params import TaskParams
from conevo.task.scenario import draw_scenarios
from conevo.task.scripted import run_scripted
from conevo.task.trials import Trials

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"
#: The committed studies whose teams are tested (fixed, so that the figures stay put).
STUDIES = ("budget", "cooperation", "cooperation-extended")


def committed_teams() -> list[tuple[str, str, dict]]:
    """(kind, file, logs) of every committed team of clones and fittest CONE-2 team."""
    found = []
    for kind, pattern in (("neat fittest (clones)", "**/runs/*-neat-run*/final.json"),
                          ("homogeneous control (clones)", "**/runs/*/homogeneous.json"),
                          ("cone2 fittest", "**/runs/*-cone2-run*/final.json")):
        for path in sorted(p for study in STUDIES for p in (RESULTS / study).glob(pattern)):
            logs = json.loads(path.read_text())
            if np.asarray(logs["grips"]).sum() > 0:
                found.append((kind, str(path.relative_to(RESULTS.parent.parent)), logs))
    return found


def specialties(env_id: int) -> np.ndarray:
    """Half the team per block type of the schema (7 B and 3 C in environment 10)."""
    kinds = sorted(set(get_environment(env_id).schema_types().tolist()))
    if env_id == 10:
        return np.array([1] * 7 + [2] * 3)
    return np.array([kinds[i * len(kinds) // 10] for i in range(10)])


def scripted_teams(seeds: int) -> list[tuple[str, str, dict]]:
    params = TaskParams.from_model("plausible")
    found = []
    for env_id in range(1, 11):
        env = get_environment(env_id)
        for seed in range(seeds):
            for kind, team in (("scripted, alike robots", {"random_order": True}),
                               ("scripted specialists", {"specialties": specialties(env_id)})):
                rng = np.random.default_rng([env_id, seed])
                scen = draw_scenarios(params, env, 10, 10, rng)
                out = run_scripted(params, env,
                                   Trials.build(np.zeros((1, 10), np.int64), scen), rng, **team)
                logs = {"grips": out.grips[0, :, :10].tolist(),
                        "switches": out.switches[0, :, :10].tolist(),
                        "hold_steps": out.hold_steps[0, :, :10].tolist()}
                found.append((kind, f"env {env_id} seed {seed}", logs))
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="folder for teams.csv and rates.csv")
    parser.add_argument("--seeds", type=int, default=2, help="scripted teams per environment")
    args = parser.parse_args()
    rows = []
    for kind, source, logs in committed_teams() + scripted_teams(args.seeds):
        test = homogeneity_test(logs["grips"])
        labels = [b.label for b in team_behaviour(logs)]
        rows.append({"kind": kind, "team": source, "lifetimes": len(logs["grips"]),
                     "labels": "".join("-" if x == "none" else x for x in labels),
                     "labels_heterogeneous": is_heterogeneous(labels),
                     "p_exchangeable": round(test.p_value, 4),
                     "heterogeneous": is_heterogeneous(labels) and test.p_value < ALPHA})
    rates = []
    for kind in dict.fromkeys(r["kind"] for r in rows):
        mine = [r for r in rows if r["kind"] == kind]
        rates.append({"kind": kind, "teams": len(mine),
                      "labels_heterogeneous": sum(r["labels_heterogeneous"] for r in mine),
                      "test_rejects": sum(r["p_exchangeable"] < ALPHA for r in mine),
                      "heterogeneous": sum(r["heterogeneous"] for r in mine)})
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, table in (("teams.csv", rows), ("rates.csv", rates)):
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(table[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(table)
        atomic_write(out / name, buf.getvalue().encode())
    for r in rates:
        print(f"{r['kind']}: {r['teams']} teams, labels heterogeneous {r['labels_heterogeneous']}"
              f", test rejects {r['test_rejects']}, heterogeneous {r['heterogeneous']}")


if __name__ == "__main__":
    main()
