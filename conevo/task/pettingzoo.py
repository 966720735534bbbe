"""The task as a PettingZoo environment: one agent per robot, for learners of any kind.

:func:`parallel_env` gives the native ``ParallelEnv`` (every robot acts at once, as in the
task); :func:`env` the AEC form through PettingZoo's conversion, with the usual wrappers
(out-of-bounds actions clipped with a warning, call order enforced); :func:`raw_env` the
unwrapped AEC form. Each takes the keyword options of :class:`CollectiveConstructionEnv`.

Observations are the controller inputs of :attr:`TaskParams.input_names` (``Box(0, 1)``,
named by the environment's ``observation_names``); its ``state()`` is the whole arena as one
vector, for a centralised critic (named by ``state_names``). Actions are the three motor
outputs in [0, 1] (the highest one is executed, decisions D2); anything else raises
``ValueError``. A robot missing from the action dict stands still: it neither moves nor
grips that step. A
step's reward for a robot is what its fitness gained in that step: the time-decayed share of
each block it helped connect plus any delivery credit, over R_max, so a lifetime's rewards add
up to the robot's selection fitness. Episodes end (terminated) when the schema is complete and
are cut (truncated) after ``max_cycles`` steps. The rules are those of the NumPy reference
world; frames are drawn as the replay GIFs are (:mod:`conevo.task.animation`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils import parallel_to_aec, wrappers

from conevo.task.animation import ArenaPainter, ArenaState
from conevo.task.environments import get_environment
from conevo.task.params import TaskParams, model_names
from conevo.task.reference import World
from conevo.task.scenario import draw_scenarios
from conevo.validation import InputError

#: The keyword options of :func:`parallel_env`, :func:`env` and :func:`raw_env`.
OPTIONS = ("env_id", "n_robots", "model", "max_cycles", "render_mode")


class CollectiveConstructionEnv(ParallelEnv):
    """``n_robots`` robots in environment ``env_id`` of Table I.

    ``model`` is a model reading's name (see ``MODELS``) or a :class:`TaskParams`;
    ``max_cycles`` (default: the task's lifetime, ``iterations``) cuts an episode short;
    ``render_mode`` is ``None``, ``"rgb_array"`` (:meth:`render` returns the frame) or
    ``"human"`` (each reset and step shows the frame in a matplotlib window; needs an
    interactive matplotlib backend, imported only then).
    """

    metadata = {"name": "conevo_collective_construction_v0",
                "render_modes": ["human", "rgb_array"], "render_fps": 20,
                "is_parallelizable": True}

    def __init__(self, *, env_id: int = 1, n_robots: int = 10,
                 model: str | TaskParams = "literal", max_cycles: int | None = None,
                 render_mode: str | None = None) -> None:
        self.environment = get_environment(env_id)
        if isinstance(n_robots, bool) or not isinstance(n_robots, (int, np.integer)) \
                or n_robots < 1:
            raise InputError(f"n_robots must be an integer >= 1, got {n_robots!r}")
        if isinstance(model, TaskParams):
            self.params = model
        elif isinstance(model, str):
            self.params = TaskParams.from_model(model)
        else:
            raise InputError(f"model must be a model name ({model_names()}) or a "
                             f"TaskParams, got {model!r}")
        lifetime = self.params.iterations
        if max_cycles is None:
            max_cycles = lifetime
        if isinstance(max_cycles, bool) or not isinstance(max_cycles, (int, np.integer)) \
                or not 1 <= max_cycles <= lifetime:
            raise InputError(f"max_cycles must be an integer in 1..{lifetime} (the task's "
                             f"lifetime), got {max_cycles!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(f"render_mode must be one of "
                             f"{', '.join(self.metadata['render_modes'])} or None, "
                             f"got {render_mode!r}")
        self.max_cycles = int(max_cycles)
        self.render_mode = render_mode
        self.possible_agents = [f"robot_{i}" for i in range(int(n_robots))]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents: list[str] = []
        self.world: World | None = None
        self._rng = np.random.default_rng()  # OS entropy until reset(seed=...), as in Gymnasium
        self._painter = None
        self._window = None
        # every robot has the same spaces; the same objects are returned on every call
        self._observation_space = spaces.Box(0.0, 1.0, (self.params.n_inputs,), np.float64)
        self._action_space = spaces.Box(0.0, 1.0, (3,), np.float64)
        self.state_names = state_names(len(self.possible_agents),
                                       len(self.environment.block_types()))
        self.state_space = spaces.Box(0.0, 1.0, (len(self.state_names),), np.float64)

    @property
    def observation_names(self) -> tuple[str, ...]:
        """What each entry of a robot's observation is, in order (:attr:`TaskParams.input_names`:
        the 22 sensors of decisions C1, then the reading's extra inputs)."""
        return self.params.input_names

    def observation_space(self, agent: str) -> spaces.Box:
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Box:
        return self._action_space

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """A fresh scene, drawn from the generator that ``seed`` (if given) seeds.

        Returns the observations and infos of every agent.
        """
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        n = len(self.possible_agents)
        scen = draw_scenarios(self.params, self.environment, n, 1, self._rng)
        self.world = World(self.params, self.environment, scen.robots, scen.blocks,
                           np.array([n]), scen.keys)
        self.agents = list(self.possible_agents)
        self._credit = np.zeros(n)
        if self.render_mode == "human":
            self._show()
        return self._observations(), {a: {} for a in self.agents}

    def state(self) -> np.ndarray:
        """The whole arena as one vector in [0, 1] (``state_space``; each entry named by
        ``state_names``), what a centralised critic is given: for each robot its position and
        the type of the block it holds (one-hot, all zero when it holds none); for each block,
        in the environment's order (A's, then B's, then C's), its position, its type (one-hot)
        and whether it is connected (a connected block stays where it joined); the structure
        built so far, ``schema[lo:hi]``, as ``lo`` and ``hi`` over the schema's length; and the
        share of the lifetime gone, ``t / iterations``."""
        if self.world is None:
            raise InputError("there is no state before reset()")
        w = self.world
        n_types = len(w.p.rewards)
        held = np.zeros((w.R, n_types))
        holds = w.holding[0] >= 0
        held[holds, w.btype[w.holding[0][holds]]] = 1.0
        robots = np.hstack([np.clip(w.rpos[0], 0.0, 1.0), held])
        blocks = np.hstack([np.clip(w.bpos[0], 0.0, 1.0), np.eye(n_types)[w.btype],
                            w.connected[0][:, None]])
        length = len(self.environment.schema)
        progress = [w.lo[0] / length, w.hi[0] / length, w.t / w.p.iterations]
        return np.concatenate([robots.ravel(), blocks.ravel(), progress]).astype(np.float64)

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """One iteration: every robot in ``actions`` acts, the others stand still.

        Returns the observations, rewards, terminations, truncations and infos of the agents
        that were live.
        """
        if not self.agents:
            raise InputError("the episode is over (or never began): call reset() first")
        if not isinstance(actions, Mapping):
            raise InputError(f"actions must be a dict of agent name -> action, got "
                             f"{type(actions).__name__} {actions!r:.60}")
        w = self.world
        n = len(self.possible_agents)
        outputs = np.full((1, n, 3), 0.5)
        outputs[..., 2] = 0.0  # what a robot that stands still reads as its previous outputs
        acting = np.zeros((1, n), bool)
        for agent, action in actions.items():
            i = self._agent_index(agent)
            outputs[0, i] = self._motor_outputs(agent, action)
            acting[0, i] = True
        w.step(outputs, acting)
        credit = (w.fitness[0] + w.shaping[0]) / self.environment.r_max
        gained, self._credit = credit - self._credit, credit
        done = bool(w.done[0])
        cut = w.t >= self.max_cycles and not done
        obs = self._observations()
        rewards = {a: float(gained[self._index[a]]) for a in self.agents}
        terms = {a: done for a in self.agents}
        truncs = {a: cut for a in self.agents}
        infos = {a: {"team_fitness": float(w.team_fitness()[0])} for a in self.agents}
        if done or cut:
            self.agents = []
        if self.render_mode == "human":
            self._show()
        return obs, rewards, terms, truncs, infos

    def render(self) -> np.ndarray | None:
        """The frame of the arena now (``"rgb_array"``); ``None`` in the other modes."""
        if self.render_mode is None:
            from gymnasium import logger

            logger.warn("render() was called without a render_mode: nothing is drawn")
            return None
        if self.render_mode == "human":
            return None
        return self._frame()

    def close(self) -> None:
        """Close the window of ``"human"`` mode, if one was opened."""
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window[0])
            self._window = None

    def _frame(self) -> np.ndarray:
        if self.world is None:
            raise InputError("nothing to draw before reset()")
        if self._painter is None:
            self._painter = ArenaPainter(self.params, self.environment)
        return self._painter.frame(ArenaState.of(self.world), f"env {self.environment.id}")

    def _show(self) -> None:
        import matplotlib.pyplot as plt

        frame = self._frame()
        if self._window is None:
            fig = plt.figure(figsize=(frame.shape[1] / 100, frame.shape[0] / 100), dpi=100)
            ax = fig.add_axes((0, 0, 1, 1))
            ax.set_axis_off()
            self._window = (fig, ax.imshow(frame))
        else:
            self._window[1].set_data(frame)
        plt.pause(1 / self.metadata["render_fps"])

    def _agent_index(self, agent: Any) -> int:
        if agent not in self._index:
            raise InputError(f"unknown agent {agent!r}: the agents are robot_0.."
                             f"robot_{len(self.possible_agents) - 1}")
        return self._index[agent]

    def _motor_outputs(self, agent: str, action: Any) -> np.ndarray:
        """The three motor outputs of ``action``, clipped to [0, 1]: three finite real
        numbers (integers or floats; not booleans, complex numbers, strings or objects)."""
        try:
            out = np.asarray(action)
        except (TypeError, ValueError):  # ragged sequences
            out = None
        if out is None or out.dtype.kind not in "iuf" or out.shape != (3,) \
                or not np.isfinite(out).all():
            raise InputError(f"the action of {agent} must be 3 finite numbers, got "
                             f"{action!r:.60}")
        return np.clip(out.astype(np.float64), 0.0, 1.0)

    def _observations(self) -> dict[str, np.ndarray]:
        x = np.clip(self.world.observe()[0], 0.0, 1.0)
        return {a: x[self._index[a]] for a in self.agents}


def state_names(robots: int, blocks: int) -> tuple[str, ...]:
    """The name of each entry of :meth:`CollectiveConstructionEnv.state`, in order."""
    types = ("A", "B", "C")
    names = [f"robot_{i}_{what}" for i in range(robots)
             for what in ("x", "y", *(f"holds_{t}" for t in types))]
    names += [f"block_{j}_{what}" for j in range(blocks)
              for what in ("x", "y", *(f"is_{t}" for t in types), "connected")]
    return (*names, "structure_lo", "structure_hi", "time")


def parallel_env(**options: Any) -> CollectiveConstructionEnv:
    """The task as a PettingZoo ``ParallelEnv`` (options: ``OPTIONS``)."""
    unknown = sorted(set(options) - set(OPTIONS))
    if unknown:
        raise InputError(f"unknown option {unknown[0]!r}: choose from {', '.join(OPTIONS)}")
    return CollectiveConstructionEnv(**options)


def raw_env(**options: Any) -> AECEnv:
    """The AEC form of :func:`parallel_env`, without the wrappers of :func:`env`."""
    return parallel_to_aec(parallel_env(**options))


def env(**options: Any) -> AECEnv:
    """The task as a PettingZoo ``AECEnv``: :func:`raw_env` with the usual wrappers."""
    return wrappers.OrderEnforcingWrapper(wrappers.ClipOutOfBoundsWrapper(raw_env(**options)))
