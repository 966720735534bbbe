"""Experiment configuration: profiles (TOML in the package), overrides, strict validation.

A profile has four sections: ``run`` (the protocol), ``task`` (any
:class:`~conevo.task.params.TaskParams` option plus ``model``, the reading they start from),
``cone2`` (any :class:`~conevo.algorithms.cone2.CONE2Config` field or ``Breeding`` field) and
``neat`` (any :class:`~conevo.algorithms.neat.NEATConfig` field). ``--set key=value`` changes
one key in the grammar of :mod:`conevo.overrides`: ``task.walls`` names its section, a bare
``walls`` is taken for the one section with such a key (:func:`profile_keys`). Unknown keys,
wrong types and impossible values raise ``ValueError`` naming the key. ``model =
"preferred"`` (the shipped ``first``, ``quick`` and ``paper`` profiles) is resolved to
:data:`~conevo.task.params.PREFERRED_MODEL` as a profile is loaded or changed, so that every
stored record names the reading itself (:func:`concrete_model`).
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from conevo.experiments.footprint import check_run_fits
from conevo.experiments.methods import make_method
from conevo.overrides import locate, split_sections
from conevo.registry import method_names, method_spec
from conevo.storage import parse_toml, read_text
from conevo.task.environments import get_environment
from conevo.task.options import TASK_KEYS, task_params
from conevo.task.params import PREFERRED, TaskParams, model_name
from conevo.validation import InputError, check_int, check_numbers, did_you_mean


def sections() -> tuple[str, ...]:
    """The sections of a profile: ``run``, ``task`` and one per registered method."""
    return ("run", "task", *method_names())


#: The ``run`` keys, their smallest and largest values: at least 100 times the paper's
#: (500 generations, 600 team trials, 3 lifetimes, 20 evaluation lifetimes, 10 robots), and a
#: run's memory is checked on top (:mod:`conevo.experiments.footprint`).
RUN_KEYS: dict[str, tuple[int, int]] = {
    "generations": (1, 100_000),
    "team_trials_per_generation": (1, 100_000),
    "lifetimes": (1, 1_000),
    "eval_lifetimes": (1, 10_000),
    "max_robots": (1, 1_000),
    "checkpoint_every": (1, 100_000),
    "reeval_lifetimes": (0, 10_000),
}
#: ``run`` keys a profile may leave out, and their value then: the fittest team is the best
#: single team trial (:mod:`conevo.experiments.fittest`).
RUN_DEFAULTS: dict[str, int] = {"reeval_lifetimes": 0}


def profile_names() -> list[str]:
    """Profiles shipped with the package."""
    folder = resources.files("conevo.experiments") / "profiles"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_profile(name_or_path: str) -> dict[str, Any]:
    """A profile by name (``paper``, ``quick``, ``smoke``) or from a TOML file."""
    if name_or_path in profile_names():
        text = (resources.files("conevo.experiments") / "profiles" /
                f"{name_or_path}.toml").read_text()
        source = name_or_path
    else:
        path = Path(name_or_path)
        if not path.suffix == ".toml" or not path.exists():
            raise InputError(f"unknown profile {name_or_path!r}"
                             f"{did_you_mean(name_or_path, profile_names())}: choose one of "
                             f"{', '.join(profile_names())} or give a .toml file")
        text, source = read_text(path), str(path)
    data = parse_toml(text, f"profile {source}")
    unknown = set(data) - set(sections()) - {"description"}
    if unknown:
        raise InputError(f"profile {source}: unknown section {sorted(unknown)[0]!r}")
    for section in sections():
        if not isinstance(data.get(section, {}), dict):
            raise InputError(f"profile {source}: {section} must be a table ([{section}]), "
                             f"got {data[section]!r}")
    profile = {s: dict(data.get(s, {})) for s in sections()}
    profile["name"] = source
    concrete_model(profile["task"])
    return profile


def concrete_model(task: dict[str, Any]) -> dict[str, Any]:
    """``task`` (a profile's or a reading's task options) with ``model = "preferred"``
    replaced, in place, by the reading it stands for today."""
    if task.get("model") == PREFERRED:
        task["model"] = model_name(PREFERRED)
    return task


def profile_keys() -> dict[str, frozenset[str]]:
    """The keys each section of a profile takes: what a bare ``--set`` key is looked up in."""
    return {"run": frozenset(RUN_KEYS), "task": TASK_KEYS,
            **{m: method_spec(m).method_class().keys() for m in method_names()}}


def apply_overrides(profile: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``profile`` with ``--set`` values (``section.key`` or a bare ``key``)
    applied."""
    out = copy.deepcopy(profile)
    for section, values in split_sections(overrides, profile_keys()).items():
        out[section].update(values)
    concrete_model(out["task"])
    return out


@dataclass(frozen=True)
class RunConfig:
    """The resolved, validated configuration of one evolutionary run."""

    method: str
    env: int
    seed: int
    profile: str
    generations: int
    team_trials_per_generation: int
    lifetimes: int
    eval_lifetimes: int
    max_robots: int
    checkpoint_every: int
    #: Lifetimes on which each generation's best team is re-evaluated to pick the fittest
    #: team; 0: the best single team trial (:mod:`conevo.experiments.fittest`).
    reeval_lifetimes: int
    task: TaskParams
    algorithm: dict[str, Any]  # the cone2 or neat section, validated by the strategy

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": self.method, "env": self.env, "seed": self.seed, "profile": self.profile,
            "run": {k: getattr(self, k) for k in RUN_KEYS},
            "task": self.task.to_dict(), "algorithm": dict(self.algorithm),
        }

    def to_profile(self) -> dict[str, Any]:
        """A profile that resolves to this configuration (every run and task value, the
        method's own section): what a resume that gives no options starts from."""
        return {"name": self.profile, "run": {k: getattr(self, k) for k in RUN_KEYS},
                "task": self.task.to_dict(),
                **{m: dict(self.algorithm) if m == self.method else {} for m in method_names()}}

    def fingerprint(self) -> str:
        """SHA-256 of :meth:`to_dict`: what ties a checkpoint to the run that wrote it."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RunConfig:
        """Inverse of :meth:`to_dict`; anything else raises ``ValueError``."""
        try:
            return cls(method=d["method"], env=d["env"], seed=d["seed"], profile=d["profile"],
                       task=TaskParams.from_dict(d["task"]), algorithm=dict(d["algorithm"]),
                       **{k: {**RUN_DEFAULTS, **d["run"]}[k] for k in RUN_KEYS})
        except (KeyError, TypeError) as exc:
            raise InputError(f"not a run configuration ({type(exc).__name__} {exc})") from None


def resolve(profile: dict[str, Any], method: str, env: int, seed: int) -> RunConfig:
    """Validate a profile (with overrides applied) for one run."""
    method_spec(method)
    get_environment(env)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {seed!r}")
    keys = profile_keys()
    for section in sections():
        for key in sorted(profile[section]):
            locate(f"{section}.{key}", keys)
            check_numbers(section, key, profile[section][key])
    run = {**RUN_DEFAULTS, **profile["run"]}
    missing = set(RUN_KEYS) - set(run)
    if missing:
        raise InputError(f"profile {profile['name']} lacks run option {sorted(missing)[0]!r}")
    for key, (low, high) in RUN_KEYS.items():
        check_int("run", key, run[key], low, high)
    params = task_params(profile["task"])
    cfg = RunConfig(method=method, env=env, seed=seed, profile=profile["name"],
                    task=params, algorithm=dict(profile[method]), **run)
    for other in method_names():  # the section of the method not run is checked too
        if other != method:
            make_method(dataclasses.replace(cfg, method=other,
                                            algorithm=dict(profile[other]))).config()
    check_run_fits(cfg, make_method(cfg).config())  # config() validates the section
    return cfg


def profile_values(name_or_path: str = "quick") -> dict[str, dict[str, Any]]:
    """Every key ``--set`` takes in the experiment commands, by section, at its value under
    the profile ``name_or_path`` (its own value, else the package default; the task's under
    the profile's reading): what ``conevo options`` lists. A key the method refuses in a
    profile (``neat.slope``: ``task.sigmoid_slope`` sets it) is left out."""
    profile = load_profile(name_or_path)
    keys = profile_keys()
    cfg = resolve(profile, method_names()[0], 1, 0)
    values: dict[str, dict[str, Any]] = {"run": {k: getattr(cfg, k) for k in sorted(RUN_KEYS)},
                                         "task": cfg.task.to_dict()}
    for method in method_names():
        joined = make_method(dataclasses.replace(cfg, method=method,
                                                 algorithm=dict(profile[method])))
        config = dataclasses.asdict(joined.config())
        found = {**config, **config.pop("breeding", {}), **joined.join_options()}
        values[method] = {}
        for key in sorted(keys[method] & set(found)):
            try:
                make_method(dataclasses.replace(joined.cfg, algorithm={
                    **joined.cfg.algorithm, key: found[key]})).config()
            except ValueError:
                continue
            values[method][key] = found[key]
    return values
