"""What a finished run wrote, with the clock left out, for comparing runs."""

import csv
import json

from conevo.experiments.run import CLOCK_COLUMNS


def metrics(folder):
    """The rows of ``metrics.csv`` without the clock columns."""
    with open(folder / "metrics.csv") as f:
        return [{k: v for k, v in row.items() if k not in CLOCK_COLUMNS}
                for row in csv.DictReader(f)]


def final(folder):
    """``final.json`` without its wall time and its seal."""
    data = json.loads((folder / "final.json").read_text())
    data.pop("wall_s")
    data.pop("__sha256__")  # the seal covers the clock
    return data
