"""A sweep over model readings: one study per reading, the same seeds for all of them.

A *reading* is a named set of task options (the choices the paper leaves open, decisions N).
Each reading gets a study in ``readings/<name>/`` with the profile's task options plus the
reading's; every study uses the sweep's seed, so run k of every reading starts from the same
seed (common random numbers across readings). ``readings.csv`` and ``readings.png`` summarise
the final team fitness of every reading x environment x method against that reading's random
floor and scripted ceiling (:mod:`conevo.analysis.readings`).

``standard`` is the sweep of issue 5: the literal reading, each option alone, all of them
together, and all but one for each. The torus and wall sensing exclude each other (a torus
has no walls), so "all together" comes twice: ``all`` with the torus (the probe of decisions N
found the walls decide learnability) and ``all_bounded`` with wall sensing in its place, the
arena the paper describes; ``all_but_<option>`` drops one option of ``all`` (``all_but_walls``
is every option in the bounded arena without wall sensing).
"""

from __future__ import annotations

import copy
import re
from contextlib import ExitStack
from dataclasses import asdict
from pathlib import Path
from typing import Any

from conevo.experiments.config import concrete_model
from conevo.experiments.folders import refuse_links
from conevo.experiments.resume import flatten, read_record, write_or_check
from conevo.experiments.study import Study, StudySession, execute_tagged, grid, grid_options
from conevo.registry import method_names
from conevo.storage import output_folder, output_path, parse_toml, read_text
from conevo.task.params import MODELS, TaskParams
from conevo.validation import InputError, check_distinct, did_you_mean

#: Each option of the readings issue, at the value the sweep turns it on with.
OPTIONS: dict[str, Any] = {
    "hidden_bias": True,
    "output_bias": True,
    "sigmoid_slope": 4.9,
    "motor_noise": 0.005,
    "walls": "torus",
    "wall_sensing": True,
    "holding_input": True,
    "zone_sensor": "binary",
    "delivery_credit": 0.5,
}
_NAME = re.compile(r"^[A-Za-z0-9_]+$")
#: The environments of a sweep unless others are given (the readings issue's 1 and 6).
DEFAULT_ENVS = [1, 6]
#: What ``sweep.json`` holds (beside the version), in the order :class:`Sweep` takes it.
RECORD_KEYS = ("profile", "readings", "envs", "methods", "runs", "seed")


def standard_readings() -> dict[str, dict[str, Any]]:
    """literal, each option alone, all, all_bounded, and all_but_<option> for each of all."""
    everything = {k: v for k, v in OPTIONS.items() if k != "wall_sensing"}
    readings: dict[str, dict[str, Any]] = {"literal": {}}
    readings.update({name: {name: value} for name, value in OPTIONS.items()})
    readings["all"] = dict(everything)
    readings["all_bounded"] = {**{k: v for k, v in everything.items() if k != "walls"},
                               "wall_sensing": True}
    for name in everything:
        readings[f"all_but_{name}"] = {k: v for k, v in everything.items() if k != name}
    return readings


#: The key that limits a reading to some of the sweep's methods.
METHODS_KEY = "methods"


def section_tables() -> tuple[str, ...]:
    """Sub-tables of a reading that set a profile section other than the task: ``run`` and
    each method's."""
    return ("run", *method_names())


def load_readings(spec: str) -> dict[str, dict[str, Any]]:
    """Readings from a TOML file (one table per reading), ``standard``, or names.

    Names may be readings of the standard sweep or model presets (``literal,plausible``).
    In a file, a reading's keys are task options, except its sub-tables ``[name.run]``,
    ``[name.cone2]`` and ``[name.neat]``, which set those sections of the profile (so that a
    sweep can compare algorithm options too), and ``methods``, a list that runs the reading
    for those of the sweep's methods only. Every reading's task options are checked against
    :class:`TaskParams`; the sections are checked when the studies are built.
    """
    if spec.endswith(".toml"):
        path = Path(spec)
        try:
            text = read_text(path)
        except FileNotFoundError:
            raise FileNotFoundError(f"no such readings file: {path}") from None
        data = parse_toml(text, f"readings file {path}")
        lone = [name for name, options in data.items() if not isinstance(options, dict)]
        if lone:
            raise InputError(f"readings file {path}: {lone[0]} must be a table "
                             f"([{lone[0]}]) of task options")
        readings = {name: concrete_model(dict(options)) for name, options in data.items()}
    elif spec == "standard":
        readings = standard_readings()
    else:
        known = {**{m: {"model": m} for m in MODELS}, **standard_readings()}
        names = [n.strip() for n in spec.split(",") if n.strip()]
        check_distinct("--readings", names)
        readings = {}
        for name in names:
            if name not in known:
                raise InputError(f"unknown reading {name!r}"
                                 f"{did_you_mean(name, ['standard', *known])}: give a .toml "
                                 f"file, 'standard', or names from {', '.join(sorted(known))}")
            readings[name] = known[name]
    if not readings:
        raise InputError("no readings given")
    for name, options in readings.items():
        if not _NAME.match(name):
            raise InputError(f"reading name {name!r}: use letters, digits and _ only")
        opts = task_options(options)
        TaskParams.from_model(opts.pop("model", "literal"), **opts)
        known = method_names()
        methods = options.get(METHODS_KEY, list(known))
        if not isinstance(methods, list) or not methods or set(methods) - set(known):
            raise InputError(f"reading {name}: methods must be a list of "
                             f"{', '.join(known)}, got {methods!r}")
        check_distinct(f"reading {name}: methods", methods)
        for section in section_tables():
            if not isinstance(options.get(section, {}), dict):
                raise InputError(f"reading {name}: {section} must be a table of "
                                 f"{section} options ([{name}.{section}])")
    return readings


def task_options(reading: dict[str, Any]) -> dict[str, Any]:
    """The task options of a reading (its keys but the section tables and ``methods``)."""
    return {k: v for k, v in reading.items() if k not in (*section_tables(), METHODS_KEY)}


def _ordered(stored: Any) -> dict[str, dict[str, Any]]:
    """The readings of ``sweep.json`` in their order: ``[name, options]`` pairs, or the object
    an older conevo wrote (whose order, sorted by name, is all it kept)."""
    if isinstance(stored, dict):
        return stored
    if not isinstance(stored, list) or not all(
            isinstance(p, list) and len(p) == 2 and isinstance(p[0], str)
            and isinstance(p[1], dict) for p in stored):
        raise InputError("readings must be [name, options] pairs")
    return dict(stored)


class Sweep:
    """A study per reading, in ``out/readings/<name>``; ``sweep.json`` records the sweep."""

    def __init__(self, profile: dict[str, Any], readings: dict[str, dict[str, Any]],
                 envs: list[int], methods: list[str], runs: int, seed: int,
                 out: str | Path) -> None:
        self.out = output_path(out)
        self.profile, self.readings = profile, readings
        self.envs, self.methods, self.runs, self.seed = list(envs), list(methods), runs, seed
        self.studies: dict[str, Study] = {}
        for name, options in readings.items():
            reading_profile = copy.deepcopy(profile)
            reading_profile["task"].update(task_options(options))
            for section in section_tables():
                reading_profile[section].update(options.get(section, {}))
            chosen = [m for m in methods if m in options.get(METHODS_KEY, methods)]
            if not chosen:
                raise InputError(f"reading {name} runs none of the methods {methods}")
            self.studies[name] = Study(reading_profile, envs, chosen, runs, seed,
                                       self.out / "readings" / name)

    @classmethod
    def from_options(cls, out: str | Path, resume: bool = False, readings: str | None = None,
                     profile: str | None = None, envs: list[int] | None = None,
                     methods: list[str] | None = None, runs: int | None = None,
                     seed: int | None = None, overrides: dict[str, Any] | None = None
                     ) -> Sweep:
        """The sweep ``conevo sweep`` runs in ``out``: from the options (the ``standard``
        readings, environments 1 and 6, the rest as :func:`~conevo.experiments.study.grid`
        has them), or, resuming a sweep the folder holds, the stored one, with which every
        option given must agree (:meth:`prepare` names those that do not)."""
        out = output_path(out)
        given = any(v is not None for v in (readings, profile, envs, methods, runs, seed)) \
            or overrides
        stored = None
        if resume and ((out / "sweep.json").exists() or not given):
            stored = cls.stored(out)
            if not given:
                return stored
        if stored is None:
            envs = DEFAULT_ENVS if envs is None else envs
            readings = "standard" if readings is None else readings
        chosen = stored.readings if readings is None else load_readings(readings)
        grid_profile, envs, methods, runs, seed = grid(stored, profile, envs, methods, runs,
                                                       seed, overrides)
        return cls(grid_profile, chosen, envs, methods, runs, seed, out)

    @classmethod
    def stored(cls, out: str | Path) -> Sweep:
        """The sweep whose ``sweep.json`` is in ``out``; ``ValueError`` naming the folder when
        there is none, it is damaged, or another version of conevo wrote it."""
        out = output_path(out)
        record = read_record(out, "sweep.json", "sweep", RECORD_KEYS)
        try:
            record["readings"] = _ordered(record["readings"])
            return cls(*(record[k] for k in RECORD_KEYS), out)
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"damaged file {out / 'sweep.json'}: {exc}") from None

    def _record(self) -> dict[str, Any]:
        # the readings as [name, options] pairs: a JSON object's keys are written sorted, and
        # the first reading is the baseline of gaps.csv
        return {**{k: getattr(self, k) for k in RECORD_KEYS},
                "readings": [[name, options] for name, options in self.readings.items()]}

    def options(self) -> dict[str, Any]:
        """The sweep as option -> value (``--readings``, ``reading.NAME.KEY``, ``task.walls``):
        what a resume compares (the names, not their order: the runs are the same)."""
        return {"--readings": sorted(self.readings), **flatten(self.readings, "reading."),
                **grid_options(self)}

    def prepare(self, resume: bool) -> None:
        """Write ``sweep.json``, or check that the sweep it records is this one."""
        write_or_check(self.out, "sweep.json", "sweep", resume, self._record(), self.options(),
                       lambda: Sweep.stored(self.out).options())

    @property
    def total_runs(self) -> int:
        return sum(len(s.specs) for s in self.studies.values())

    def execute(self, executor, resume: bool = False, progress=None) -> Path:
        """Run every reading's study, then write ``readings.csv`` and ``readings.png``."""
        from conevo.analysis.readings import write_summary

        output_folder(self.out)
        refuse_links(self.out, ["readings", *(Path("readings") / n for n in self.studies)])
        self.prepare(resume)
        # every reading's runs go to the executor at once, so no core waits for the last run
        # of one reading while the next reading's could start
        with ExitStack() as stack:
            sessions: list[StudySession] = []

            def step(*_: int) -> None:
                if progress is not None:
                    progress(sum(len(s.rows) for s in sessions), self.total_runs)

            for study in self.studies.values():
                sessions.append(stack.enter_context(study.session(resume, step)))
            step()
            items = [(k, asdict(spec), session.study.profile)
                     for k, session in enumerate(sessions) for spec in session.todo]
            for k, row in executor.run(execute_tagged, items, None):
                sessions[k].add(row)
            for session in sessions:
                session.finish()
        return write_summary(self.out, list(self.readings))
