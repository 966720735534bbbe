"""Double pole balancing with velocities (DPV) and without (DPNV), compiled and batched.

References:
- A. Wieland, "Evolving neural network controllers for unstable systems", IJCNN 1991 (the
  equations of motion);
- F. Gomez and R. Miikkulainen, "Solving non-Markovian control tasks with neuroevolution",
  IJCAI 1999 (the benchmark, RK4 integration, ESP's figures);
- K. Stanley and R. Miikkulainen, "Evolving neural networks through augmenting topologies",
  Evolutionary Computation 10(2), 2002 (the damping fitness, the 625-start generalisation test,
  how evaluations are counted), and the cart-pole code of NEAT's C++ release, which carries
  Gomez's physics.
Settings: ``../shared/anchors.md``; ``docs/parts/benchmarks-pole.md`` lists each with its source.

State ``[x, x_dot, theta1, theta1_dot, theta2, theta2_dot]`` (m, m/s, rad, rad/s). A network
output y in [0, 1] pushes the cart with F = (y - 0.5) * 2 * 10 N for two RK4 steps of 0.01 s.
An episode ends when the cart leaves |x| <= 2.4 m or a pole leaves |theta| <= 0.628329 rad
(36 degrees). Inputs are scaled: x / 4.8, theta / 0.52, velocities / 2; DPNV sees only x,
theta1, theta2. A dense (ESP) network gets a constant 0.5 as its last input, as in Gomez's and
Stanley's code; a graph (NEAT) network's bias node holds 0.5 too, as Stanley's code loads it
(``graph_bias``; 1.0 is the ``conevo.networks.graph`` convention).

Shapes: ``starts [E, 6]`` initial states of E episodes, ``net_of [E]`` the network each
episode runs; results ``steps [E]`` (actions after which the system was still within bounds) and
``jiggle [E]`` (sum of |x| + |x_dot| + |theta1| + |theta1_dot| over the last 100 of them).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from conevo.algorithms.base import Candidate, Candidates
from conevo.algorithms.esp import ESPConfig
from conevo.algorithms.neat import NEATConfig
from conevo.benchmarks.base import BenchmarkTask, Evaluation, esp_preset, neat_preset
from conevo.networks import (
    DenseLayout,
    DenseNets,
    GraphNets,
    dense_forward_team,
    graph_forward_row,
)
from conevo.validation import InputError, is_int, is_real

GRAVITY = -9.8
MASS_CART = 1.0
MASS_POLE_1, MASS_POLE_2 = 0.1, 0.01
HALF_LENGTH_1, HALF_LENGTH_2 = 0.5, 0.05
MU_CART = 0.0005
MU_POLE = 0.000002
FORCE_MAG = 10.0
TAU = 0.01
STEPS_PER_ACTION = 2
TRACK_LIMIT = 2.4
ANGLE_LIMIT = 0.628329
#: Initial long-pole angle (``task.start_angle``), by name: ``"code"``, the 0.07 rad (4°) of
#: Gomez's and Stanley's code (under a comment that says one degree), the default; ``"text"``,
#: the 1° (0.01745 rad) of the 2002 paper's text. Any other angle is given in radians.
START_ANGLES = {"code": 0.07, "text": math.radians(1.0)}
#: Constant last input of a dense network (Gomez's and Stanley's input[6] = .5).
DENSE_BIAS_INPUT = 0.5
#: Value of a graph network's bias node in the tasks' episodes: NEAT C++ loads the same .5
#: into the bias sensor (``input[6]``, ``input[3]``) that Gomez's dense networks read.
GRAPH_BIAS_INPUT = 0.5
#: Steps over which the damping fitness measures the jiggle.
JIGGLE_WINDOW = 100
#: Start grid of the generalisation test: each of x, x_dot, theta1, theta1_dot takes these
#: fractions of the ranges ±2.16 m, ±1.35 m/s, ±3.6°, ±8.6°/s (Stanley's ``pole2_epoch``).
GRID_FRACTIONS = (0.05, 0.25, 0.5, 0.75, 0.95)
GRID_HALF_RANGES = (2.16, 1.35, 0.06283152, 0.15009752)
#: ESP presets burst after this many stagnant generations: the ``b = 10`` of the ESP port
#: edmore/cooperative-coevolution (``esp-serial``); Gomez's Java port uses 20.
ESP_BURST_AFTER = 10
#: Hidden units (sub-populations) of the ESP presets: Gomez's code's default.
ESP_HIDDEN = 10


@numba.njit(cache=True)
def derivatives(s: np.ndarray, force: float, d: np.ndarray) -> None:
    """Wieland's equations: time derivative of state ``s`` under ``force``, into ``d``."""
    sgn = 1.0 if s[1] > 0.0 else (-1.0 if s[1] < 0.0 else 0.0)
    c1, s1 = np.cos(s[2]), np.sin(s[2])
    c2, s2 = np.cos(s[4]), np.sin(s[4])
    ml1, ml2 = MASS_POLE_1 * HALF_LENGTH_1, MASS_POLE_2 * HALF_LENGTH_2
    t1 = MU_POLE * s[3] / ml1
    t2 = MU_POLE * s[5] / ml2
    f1 = ml1 * s[3] * s[3] * s1 + 0.75 * MASS_POLE_1 * c1 * (t1 + GRAVITY * s1)
    f2 = ml2 * s[5] * s[5] * s2 + 0.75 * MASS_POLE_2 * c2 * (t2 + GRAVITY * s2)
    m1 = MASS_POLE_1 * (1.0 - 0.75 * c1 * c1)
    m2 = MASS_POLE_2 * (1.0 - 0.75 * c2 * c2)
    xacc = (force - MU_CART * sgn + f1 + f2) / (MASS_CART + m1 + m2)
    d[0] = s[1]
    d[1] = xacc
    d[2] = s[3]
    d[3] = -0.75 * (xacc * c1 + GRAVITY * s1 + t1) / HALF_LENGTH_1
    d[4] = s[5]
    d[5] = -0.75 * (xacc * c2 + GRAVITY * s2 + t2) / HALF_LENGTH_2


@numba.njit(cache=True)
def rk4_step(s: np.ndarray, force: float, tau: float, work: np.ndarray) -> None:
    """One classical Runge-Kutta step of length ``tau``, in place on ``s``
    (``work [5, 6]`` is scratch: the four slopes and the trial state)."""
    k1, k2, k3, k4, y = work[0], work[1], work[2], work[3], work[4]
    derivatives(s, force, k1)
    for i in range(6):
        y[i] = s[i] + 0.5 * tau * k1[i]
    derivatives(y, force, k2)
    for i in range(6):
        y[i] = s[i] + 0.5 * tau * k2[i]
    derivatives(y, force, k3)
    for i in range(6):
        y[i] = s[i] + tau * k3[i]
    derivatives(y, force, k4)
    for i in range(6):
        s[i] += tau / 6.0 * (k1[i] + k4[i] + 2.0 * (k2[i] + k3[i]))


@numba.njit(cache=True)
def failed(s: np.ndarray) -> bool:
    """The cart left the track or a pole fell past 36 degrees."""
    return abs(s[0]) > TRACK_LIMIT or abs(s[2]) > ANGLE_LIMIT or abs(s[4]) > ANGLE_LIMIT


@numba.njit(cache=True)
def sense(s: np.ndarray, velocities: bool, x: np.ndarray) -> int:
    """Scaled sensor values into ``x``; returns how many (6 with velocities, else 3)."""
    if velocities:
        x[0], x[1], x[2] = s[0] / 4.8, s[1] / 2.0, s[2] / 0.52
        x[3], x[4], x[5] = s[3] / 2.0, s[4] / 0.52, s[5] / 2.0
        return 6
    x[0], x[1], x[2] = s[0] / 4.8, s[2] / 0.52, s[4] / 0.52
    return 3


@numba.njit(cache=True, parallel=True)
def run_episodes(dense, w_in, w_ctx, b_hid, w_out, b_out, d_slope,
                 order, n_compute, in_start, in_src, in_w, n_slots, g_slope, g_bias,
                 net_of, starts, velocities, max_steps, steps_out, jiggle_out):
    """Run every episode to failure or ``max_steps``; ``dense`` picks which network arrays
    are used (the other set may be dummies), ``g_bias`` is the value of a graph's bias node.
    Episodes run in parallel and independently."""
    for e in numba.prange(net_of.shape[0]):
        row = net_of[e : e + 1]
        s = starts[e].copy()
        x = np.zeros((1, 7))
        hidden = np.zeros((1, w_in.shape[2]))
        pre = np.zeros((1, w_in.shape[2]))
        out = np.zeros((1, w_out.shape[2]))
        act = np.zeros((1, n_slots))
        window = np.zeros(JIGGLE_WINDOW)
        work = np.empty((5, 6))
        steps = 0
        for _t in range(max_steps):
            k = sense(s, velocities, x[0])
            if dense:
                x[0, k] = DENSE_BIAS_INPUT  # the network reads only its first k + 1 inputs
                dense_forward_team(w_in, w_ctx, b_hid, w_out, b_out, d_slope, row, 1, x,
                                   hidden, out, pre)
                y = out[0, 0]
            else:
                act[0, :k] = x[0, :k]
                act[0, k] = g_bias
                graph_forward_row(order, n_compute, in_start, in_src, in_w, g_slope, row[0],
                                  act, 0)
                y = act[0, k + 1]
            force = (y - 0.5) * 2.0 * FORCE_MAG
            for _i in range(STEPS_PER_ACTION):
                rk4_step(s, force, TAU, work)
            if failed(s):
                break
            window[steps % JIGGLE_WINDOW] = abs(s[0]) + abs(s[1]) + abs(s[2]) + abs(s[3])
            steps += 1
        total = 0.0
        for j in range(max(0, steps - JIGGLE_WINDOW), steps):  # oldest first
            total += window[j % JIGGLE_WINDOW]
        steps_out[e] = steps
        jiggle_out[e] = total


_NO_DENSE = (np.zeros((1, 1, 1)), np.zeros((1, 0, 1)), np.zeros((1, 1)), np.zeros((1, 1, 1)),
             np.zeros((1, 1)), 1.0)
_NO_GRAPH = (np.zeros((1, 1), np.int32), np.zeros(1, np.int32), np.zeros((1, 2), np.int32),
             np.zeros((1, 1), np.int32), np.zeros((1, 1)), 1, 4.9)


def simulate(nets: DenseNets | GraphNets, velocities: bool, starts: np.ndarray, max_steps: int,
             net_of: np.ndarray | None = None,
             graph_bias: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Episodes of networks from ``nets`` (``net_of [E]``, default one per network) from
    ``starts [E, 6]`` (or one state for all): ``(steps [E], jiggle [E])``. A graph's bias
    node holds ``graph_bias`` (1.0 as in :mod:`conevo.networks.graph`; the tasks below load
    NEAT C++'s 0.5)."""
    net_of = np.arange(nets.size) if net_of is None else np.asarray(net_of)
    net_of = np.ascontiguousarray(net_of, dtype=np.int64)
    starts = np.ascontiguousarray(np.broadcast_to(starts, (len(net_of), 6)), dtype=np.float64)
    sensors = 6 if velocities else 3
    if isinstance(nets, DenseNets):
        if nets.n_inputs != sensors + 1 or nets.n_outputs < 1:
            raise InputError(f"dense networks need {sensors + 1} inputs (the last is the constant "
                             f"{DENSE_BIAS_INPUT}), got {nets.n_inputs}")
        dense, d, g = True, (nets.w_in, nets.w_ctx, nets.b_hid, nets.w_out, nets.b_out,
                             nets.slope), _NO_GRAPH
    elif isinstance(nets, GraphNets):
        if nets.n_inputs != sensors or nets.n_outputs < 1:
            raise InputError(f"graph networks need {sensors} inputs, got {nets.n_inputs}")
        dense, d = False, _NO_DENSE
        g = (nets.order, nets.n_compute, nets.in_start, nets.in_src, nets.in_w, nets.n_slots,
             nets.slope)
    else:
        raise InputError(f"unsupported network batch {type(nets).__name__}")
    steps = np.zeros(len(net_of), np.int64)
    jiggle = np.zeros(len(net_of))
    run_episodes(dense, *d, *g, float(graph_bias), net_of, starts, velocities, int(max_steps),
                 steps, jiggle)
    return steps, jiggle


def standard_start(theta1: float = START_ANGLES["code"]) -> np.ndarray:
    """The start state of every training episode: the long pole at ``theta1`` (0.07 rad
    unless the task's ``start_angle`` says otherwise), the rest 0."""
    return np.array([0.0, 0.0, theta1, 0.0, 0.0, 0.0])


def start_theta(name: str, value: Any) -> float:
    """``value`` of a task's ``start_angle`` in radians: a name of :data:`START_ANGLES` or an
    angle within the failure limit; an :class:`InputError` naming the task otherwise."""
    if isinstance(value, str) and value in START_ANGLES:
        return START_ANGLES[value]
    if not is_real(value) or not math.isfinite(value) or abs(value) >= ANGLE_LIMIT:
        raise InputError(f"{name} task.start_angle must be {' or '.join(map(repr, START_ANGLES))}"
                         f" or radians within ±{ANGLE_LIMIT}, got {value!r}")
    return float(value)


def generalization_starts() -> np.ndarray:
    """The 625 start states of the generalisation test, ``[625, 6]`` (x outermost)."""
    v = np.asarray(GRID_FRACTIONS)
    axes = [v * 2 * h - h for h in GRID_HALF_RANGES]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 4)
    return np.concatenate([grid, np.zeros((len(grid), 2))], axis=1)


def damping_fitness(steps: np.ndarray, jiggle: np.ndarray, episode_steps: int) -> np.ndarray:
    """Gruau's damping fitness as Stanley's code computes it:
    0.1 t / 1000 + 0.9 * 0.75 / jiggle, the second term only when t > 100."""
    t = np.asarray(steps, dtype=np.float64)
    damp = np.divide(0.75, jiggle, out=np.zeros_like(t), where=(t > JIGGLE_WINDOW) & (jiggle > 0))
    return 0.1 * t / episode_steps + 0.9 * damp


class _DoublePole(BenchmarkTask):
    """Shared parts of both tasks: network interface, generalisation test, presets.

    ``graph_bias`` is the value a graph network's bias node holds during an episode:
    :data:`GRAPH_BIAS_INPUT` (NEAT C++ loads 0.5 into it, ``CartPole::evalNet``), or 1.0, the
    :mod:`conevo.networks.graph` convention (``candidate.network().activate`` uses 1.0).
    ``esp_hidden`` is the number of hidden units of the ESP preset's network, one
    sub-population each (:data:`ESP_HIDDEN`); the population is ``esp_hidden`` times the
    preset's ``subpop_size``. ``start_angle`` is the long pole's angle at the start of every
    episode but the generalisation test's (:data:`START_ANGLES`).
    """

    velocities: bool = True
    num_outputs = 1
    #: Steps a network must balance from the standard start to pass the long test.
    long_steps = 100_000
    #: Steps of one generalisation episode.
    generalization_steps = 1_000

    def __init__(self, graph_bias: float = GRAPH_BIAS_INPUT, budget: int | None = None,
                 esp_hidden: int = ESP_HIDDEN, start_angle: float | str = "code") -> None:
        super().__init__(budget)
        self.start = standard_start(start_theta(self.name, start_angle))
        if not is_real(graph_bias) or not np.isfinite(graph_bias):
            raise InputError(f"{self.name} task.graph_bias must be a finite number, "
                             f"got {graph_bias!r}")
        if not is_int(esp_hidden) or esp_hidden < 1:
            raise InputError(f"{self.name} task.esp_hidden must be a positive integer, "
                             f"got {esp_hidden!r}")
        self.graph_bias = float(graph_bias)
        self.esp_hidden = int(esp_hidden)

    def _nets(self, candidates: Candidates) -> tuple[DenseNets | GraphNets, np.ndarray]:
        if candidates.team_size != 1:
            raise InputError(f"{self.name} evaluates single networks, got teams of "
                             f"{candidates.team_size}")
        return candidates.nets, candidates.rows[:, 0]

    def simulate(self, nets: DenseNets | GraphNets, starts: np.ndarray, max_steps: int,
                 net_of: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:func:`simulate` with this task's sensors and bias."""
        return simulate(nets, self.velocities, starts, max_steps, net_of, self.graph_bias)

    def generalization(self, nets: DenseNets | GraphNets, row: int) -> int:
        """Starts of the 625-state grid from which network ``row`` balances 1,000 steps."""
        starts = generalization_starts()
        steps, _ = self.simulate(nets, starts, self.generalization_steps,
                                 np.full(len(starts), row))
        return int((steps == self.generalization_steps).sum())

    def winner_stats(self, candidate: Candidate) -> dict[str, Any]:
        return {"generalization": self.generalization(candidate.nets, int(candidate.rows[0]))}


class DoublePoleVelocities(_DoublePole):
    """DPV: the full (Markovian) state is sensed; solved by balancing 100,000 steps.

    Fitness is the number of steps balanced. Evaluations follow Stanley's counting: every
    network of the earlier generations, and in the solving generation the networks up to and
    including the first (in candidate order) that balances 100,000 steps.
    """

    name = "dpv"
    velocities = True
    num_inputs = 6
    max_evaluations = 100_000

    def evaluate(self, candidates: Candidates) -> Evaluation:
        nets, rows = self._nets(candidates)
        steps, _ = self.simulate(nets, self.start, self.long_steps, rows)
        solved = steps == self.long_steps
        counted = int(np.argmax(solved)) + 1 if solved.any() else len(rows)
        return Evaluation(steps.astype(np.float64), solved, counted,
                          {"best_steps": int(steps.max())})

    def esp_config(self, **overrides: Any) -> ESPConfig:
        """Gomez's ESP code on 7 inputs (6 sensors and the constant 0.5): ``esp_hidden`` (10)
        feed-forward hidden units of 20 neurons each (a population of 200, 200 networks per
        generation), bursts after :data:`ESP_BURST_AFTER` stagnant generations."""
        return esp_preset(DenseLayout(7, self.esp_hidden, 1), overrides, subpop_size=20,
                          burst_after=ESP_BURST_AFTER)

    def neat_config(self, **overrides: Any) -> NEATConfig:
        """:meth:`NEATConfig.stanley2002_dpv` for 6 sensors and 1 output."""
        return neat_preset(NEATConfig.stanley2002_dpv(num_inputs=6, num_outputs=1), overrides)


#: How DPNV picks the network that takes the success test each generation.
CHAMPION_CHOICES = ("species", "best")
#: How DPNV counts the evaluations of the solving generation.
COUNT_CHOICES = ("to_winner", "generation")


class DoublePoleNoVelocities(_DoublePole):
    """DPNV: only x, theta1 and theta2 are sensed; damping fitness over 1,000-step episodes.

    Success test, run every generation on one champion: balance 100,000 steps from the
    standard start, then balance 1,000 steps from at least 200 of the 625 generalisation
    starts; the champion is then the only solved candidate. Which champion (``champion``):

    - ``"species"`` (NEAT C++ ``pole2_epoch``): the species are ranked by their best fitness;
      a species is marked untested whenever its best rises above its record of the earlier
      generations; the fittest member of the first untested species is tested and its species
      marked tested (all tested: the best species' fittest). Candidates without groups (ESP)
      are one group, so this is the generation's fittest;
    - ``"best"``: the generation's fittest candidate (first on ties).

    Evaluations (``count``): ``"to_winner"`` counts the solving generation's networks up to
    and including the winner in candidate order (NEAT C++: ``pop_size · (gen − 1)`` plus the
    winner's 0-based position, one fewer); ``"generation"`` counts the whole generation. The
    champion's long and generalisation tests are not counted (as in Stanley & Miikkulainen
    2002, whose evaluation counts include only the 1,000-step fitness episodes).
    """

    name = "dpnv"
    velocities = False
    num_inputs = 3
    max_evaluations = 1_000_000
    episode_steps = 1_000
    required_generalization = 200

    def __init__(self, graph_bias: float = GRAPH_BIAS_INPUT, champion: str = "species",
                 count: str = "to_winner", budget: int | None = None,
                 esp_hidden: int = ESP_HIDDEN, start_angle: float | str = "code") -> None:
        super().__init__(graph_bias, budget, esp_hidden, start_angle)
        for option, value, choices in (("champion", champion, CHAMPION_CHOICES),
                                       ("count", count, COUNT_CHOICES)):
            if value not in choices:
                raise InputError(f"dpnv task.{option} must be one of "
                                 f"{', '.join(map(repr, choices))}, got {value!r}")
        self.champion, self.count = champion, count
        self.start_run()

    def start_run(self) -> None:
        self._record: dict[int, float] = {}   # best fitness of each group, earlier generations
        self._tested: set[int] = set()        # groups whose champion has been tested

    def pick_champion(self, fitness: np.ndarray, groups: np.ndarray | None) -> int:
        """The candidate that takes this generation's success test (see the class)."""
        if self.champion == "best" or groups is None:
            return int(np.argmax(fitness))
        labels, first, inverse = np.unique(groups, return_index=True, return_inverse=True)
        best = np.full(labels.shape[0], -np.inf)
        np.maximum.at(best, inverse, fitness)
        ranked = np.lexsort((first, -best))   # best species first, ties by first appearance
        for k in ranked.tolist():
            label = int(labels[k])
            if best[k] > self._record.get(label, -np.inf):
                self._tested.discard(label)
            self._record[label] = max(best[k], self._record.get(label, -np.inf))
        untested = [k for k in ranked.tolist() if int(labels[k]) not in self._tested]
        k = untested[0] if untested else int(ranked[0])
        self._tested.add(int(labels[k]))
        members = np.flatnonzero(inverse == k)
        return int(members[np.argmax(fitness[members])])

    def evaluate(self, candidates: Candidates) -> Evaluation:
        nets, rows = self._nets(candidates)
        steps, jiggle = self.simulate(nets, self.start, self.episode_steps, rows)
        fitness = damping_fitness(steps, jiggle, self.episode_steps)
        champ = self.pick_champion(fitness, candidates.groups)
        long_steps, _ = self.simulate(nets, self.start, self.long_steps, rows[[champ]])
        generalization = None
        solved = np.zeros(len(rows), bool)
        if long_steps[0] == self.long_steps:
            generalization = self.generalization(nets, int(rows[champ]))
            solved[champ] = generalization >= self.required_generalization
        counted = champ + 1 if solved[champ] and self.count == "to_winner" else len(rows)
        return Evaluation(fitness, solved, counted,
                          {"champion": champ, "champion_steps": int(long_steps[0]),
                           "generalization": generalization})

    def esp_config(self, **overrides: Any) -> ESPConfig:
        """Gomez's ESP code on 4 inputs (3 sensors and the constant 0.5): ``esp_hidden`` (10)
        hidden units with an Elman context, 100 neurons each (a population of 1,000, 1,000
        networks per generation), bursts after :data:`ESP_BURST_AFTER` stagnant generations."""
        return esp_preset(DenseLayout(4, self.esp_hidden, 1, context=True), overrides,
                          subpop_size=100, burst_after=ESP_BURST_AFTER)

    def neat_config(self, **overrides: Any) -> NEATConfig:
        """:meth:`NEATConfig.stanley2002_dpnv` (NEAT C++'s ``p2nv.ne``) for 3 sensors and
        1 output."""
        return neat_preset(NEATConfig.stanley2002_dpnv(num_inputs=3, num_outputs=1), overrides)
