"""A study and its report in one resumable command (``conevo reproduce``).

The report goes to the ``report`` folder inside the study folder; a reproduction started
again with ``resume`` finishes the runs left and writes the report again.
"""

from __future__ import annotations

from collections.abc import Callable

from conevo.analysis.report import Report, write_report
from conevo.experiments.study import Study

#: Name of the report folder inside a ``reproduce`` study folder.
REPORT_FOLDER = "report"


def reproduce(study: Study, executor, resume: bool = False,
              progress: Callable[[int, int], None] | None = None) -> Report:
    """Run (or resume) ``study`` with ``executor``, then write its report; ``progress`` is
    told (done, total) with the report counted as the last step."""
    total = len(study.specs) + 1

    def step(done: int, _: int) -> None:
        if progress is not None:
            progress(done, total)

    study.execute(executor, resume=resume, progress=step)
    report = write_report(study.out, study.out / REPORT_FOLDER)
    step(total, total)
    return report
