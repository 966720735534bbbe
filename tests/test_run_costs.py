"""``scripts/run_costs.py`` (docs/scaling.md): a run's cost read from its cumulative
``metrics.csv`` columns."""

import importlib.util
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "run_costs.py"


def test_generation_costs_are_differences_of_the_cumulative_columns(tmp_path):
    spec = importlib.util.spec_from_file_location("run_costs", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    # generations of 1, 1, 2 and 4 s; the last two simulate 6 M robot-steps in 6 s
    rows = ["generation,robot_steps,wall_s", "1,1000000,1.0", "2,2000000,2.0",
            "3,4000000,4.0", "4,8000000,8.0"]
    (tmp_path / "metrics.csv").write_text("\n".join(rows) + "\n")
    cost = module.run_cost(tmp_path, window=2)
    assert cost == {"wall_s": 8.0, "early_s": 1.0, "late_s": 3.0, "late_steps_per_s": 1e6}
