"""Do the committed runs still give their results, bit for bit? Every finished run folder
under the given folders (default ``docs/results``) that has a ``fittest_team.npz``: its
fittest team re-evaluated by this tree's engine on the run's evaluation lifetimes (the same
seeded stream as the run's end), every result of ``final.json`` compared exactly::

    python scripts/reevaluate_runs.py                  # every committed run
    python scripts/reevaluate_runs.py docs/results/paper-minimal --workers 2

An engine change that claims to be exact must leave every line ``same``; the last line counts
them, and the exit status is 1 if any run differs. A run being computed (no ``final.json``) is
left out; a damaged folder is named and counted as a difference.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from conevo.experiments.run import (
    FINAL_EVALUATION_STREAM,
    evaluate_team,
    load_config,
    outcome_summary,
    stream,
)
from conevo.experiments.teamfile import load_team
from conevo.storage import load_json


def check(folder: Path) -> tuple[str, str]:
    """``(folder, "same")`` or ``(folder, what differs)``."""
    try:
        cfg, _ = load_config(folder, same_version=False)
        final = load_json(folder / "final.json")
        team = load_team(folder / "fittest_team.npz")
        out = evaluate_team(cfg, team.nets, team.rows, cfg.eval_lifetimes,
                            stream(cfg.seed, FINAL_EVALUATION_STREAM))
    except (ValueError, KeyError, OSError) as exc:
        return str(folder), f"unreadable: {exc}"
    got = outcome_summary(out, int(team.rows.size))
    differ = [k for k in got if final.get(k) != got[k]]
    return str(folder), "same" if not differ else "differs in " + ", ".join(differ)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folders", nargs="*", type=Path, default=[Path("docs/results")])
    parser.add_argument("--workers", type=int, default=1)
    args = parser.parse_args()
    runs = sorted({p.parent for f in args.folders for p in f.rglob("final.json")
                   if (p.parent / "fittest_team.npz").exists()})
    if not runs:
        raise SystemExit("reevaluate_runs: no finished run with a team file under "
                         + ", ".join(map(str, args.folders)))
    if args.workers > 1:
        with ProcessPoolExecutor(args.workers) as pool:
            results = list(pool.map(check, runs))
    else:
        results = [check(run) for run in runs]
    for folder, verdict in results:
        print(f"{verdict:>5s}  {folder}", flush=True)
    bad = sum(v != "same" for _, v in results)
    print(f"{len(results) - bad} of {len(results)} runs give their final.json bit for bit")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
