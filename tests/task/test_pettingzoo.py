"""The PettingZoo interface passes the library's own tests, plays by the rules and draws what
docs/pettingzoo.md says."""

import re
from pathlib import Path

import numpy as np
import pytest
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    render_test,
    seed_test,
    state_test,
)
from PIL import Image

from conevo.task import pettingzoo as module
from conevo.task.animation import ARENA_PIXELS, FRAME_HEIGHT, MARGIN
from conevo.task.params import MODELS, PREFERRED, TaskParams
from conevo.task.pettingzoo import CollectiveConstructionEnv, env, parallel_env, raw_env
from tests.task.frames import pixel

SHORT = TaskParams(iterations=50)
DOCS = Path(__file__).resolve().parents[2] / "docs"


def test_parallel_api():
    parallel_api_test(parallel_env(env_id=3, n_robots=4, model=SHORT), num_cycles=60)


def test_aec_api():
    api_test(env(env_id=3, n_robots=4, model=SHORT), num_cycles=60)


def test_seeds_make_episodes_repeat():
    parallel_seed_test(lambda: parallel_env(env_id=2, n_robots=3, max_cycles=30), num_cycles=40)
    seed_test(lambda: env(env_id=2, n_robots=3, max_cycles=30), num_cycles=40)


def test_max_cycles():
    max_cycles_test(module)


def test_state_passes_the_librarys_state_test():
    state_test(env(env_id=3, n_robots=4, model=SHORT), parallel_env(env_id=3, n_robots=4,
                                                                    model=SHORT), num_cycles=30)


def test_the_state_is_the_arena_as_documented():
    par = parallel_env(env_id=6, n_robots=3, model=TaskParams(iterations=40))
    with pytest.raises(ValueError, match="reset"):
        par.state()
    par.reset(seed=3)
    w = par.world
    w.holding[0, 1] = 7                         # robot 1 holds block 7, a C block of env 6
    w.connected[0, 2] = True
    w.lo[0], w.hi[0], w.t = 0, 4, 10
    state = dict(zip(par.state_names, par.state(), strict=True))
    assert par.state().shape == par.state_space.shape == (3 * 5 + 10 * 6 + 3,)
    assert (state["robot_2_x"], state["robot_2_y"]) == tuple(w.rpos[0, 2])
    assert [state[f"robot_1_holds_{t}"] for t in "ABC"] == [0, 0, 1]
    assert [state[f"robot_0_holds_{t}"] for t in "ABC"] == [0, 0, 0]
    assert (state["block_9_x"], state["block_9_y"]) == tuple(w.bpos[0, 9])
    assert [state[f"block_0_is_{t}"] for t in "ABC"] == [0, 1, 0]     # five B, then five C
    assert [state[f"block_9_is_{t}"] for t in "ABC"] == [0, 0, 1]
    assert state["block_2_connected"] == 1 and state["block_3_connected"] == 0
    assert (state["structure_lo"], state["structure_hi"], state["time"]) == (0, 0.4, 0.25)


def test_the_observations_are_named():
    par = parallel_env(env_id=1, n_robots=2, model="cooperative")
    obs, _ = par.reset(seed=0)
    assert par.observation_names == par.params.input_names
    assert len(par.observation_names) == obs["robot_0"].shape[0] == 27
    assert par.observation_names[:4] == ("block_A_N", "block_A_S", "block_A_E", "block_A_W")
    assert par.observation_names[-5:] == ("holding", "zone_N", "zone_S", "zone_E", "zone_W")


def test_render_modes():
    render_test(lambda **kw: env(env_id=6, n_robots=3, **kw))


def test_module_functions_build_the_three_forms():
    par = parallel_env(n_robots=2)
    assert isinstance(par, CollectiveConstructionEnv) and par.max_cycles == 3000
    assert par.metadata["is_parallelizable"] and par.metadata["render_fps"] > 0
    assert raw_env(n_robots=2).unwrapped.params == TaskParams()
    aec = env(n_robots=2, model="plausible", max_cycles=7, render_mode="rgb_array")
    inner = aec.unwrapped
    assert inner.params.walls == "torus" and inner.max_cycles == 7
    assert aec.render_mode == "rgb_array" and aec.possible_agents == ["robot_0", "robot_1"]


def test_rewards_sum_to_the_selection_fitness_and_episodes_end():
    par = parallel_env(env_id=1, n_robots=3, model=TaskParams(iterations=40))
    obs, _ = par.reset(seed=5)
    assert set(obs) == {"robot_0", "robot_1", "robot_2"} and obs["robot_0"].shape == (22,)
    total = np.zeros(3)
    steps = 0
    while par.agents:
        acts = {a: par.action_space(a).sample() for a in par.agents}
        _, rew, term, trunc, _ = par.step(acts)
        total += [rew[f"robot_{i}"] for i in range(3)]
        steps += 1
    assert steps == 40 and all(trunc.values()) and not any(term.values())
    w = par.world
    assert np.allclose(total, (w.fitness[0] + w.shaping[0]) / 35.0)
    again, _ = par.reset(seed=5)
    assert all(np.array_equal(again[a], obs[a]) for a in obs)  # same seed, same scene


def test_max_cycles_cuts_the_episode():
    par = parallel_env(n_robots=2, max_cycles=5)
    par.reset(seed=1)
    for step in range(1, 6):
        _, _, _, trunc, _ = par.step({a: par.action_space(a).sample() for a in par.agents})
        assert all(trunc.values()) == (step == 5)
    assert par.agents == [] and par.world.t == 5


def test_a_robot_missing_from_the_actions_stands_still_under_motor_noise():
    par = parallel_env(env_id=1, n_robots=3, model="plausible")
    par.reset(seed=2)
    start = par.world.rpos[0, 0].copy()
    rng = np.random.default_rng(0)
    for _ in range(20):
        obs, *_ = par.step({a: rng.uniform(0, 1, 3) for a in ("robot_1", "robot_2")})
        assert np.array_equal(par.world.rpos[0, 0], start)
        assert par.world.holding[0, 0] == -1 and par.world.last_actions[0, 0] == -1
    assert obs["robot_0"][19:22].tolist() == [0.5, 0.5, 0.0]  # it reads its outputs as idle
    par.step({"robot_0": [0.5, 0.5, 0.0]})                    # a zero move, noise added
    assert not np.array_equal(par.world.rpos[0, 0], start)


def test_a_frame_has_the_size_and_colours_the_docs_give():
    par = parallel_env(env_id=3, n_robots=4, render_mode="rgb_array")
    par.reset(seed=4)
    frame = par.render()
    assert frame.shape == (368, 336, 3) and frame.dtype == np.uint8
    assert tuple(frame[0, 0]) == (255, 255, 255)                       # white background
    assert tuple(frame[pixel(0.5, 0.5)]) == (0xC8, 0xE6, 0xC9)         # the zone
    w = par.world
    for x, y in w.rpos[0]:                                             # grey at 85 %
        assert np.abs(frame[pixel(x, y)].astype(int) - 110).max() <= 1
    colours = {0: (0xE4, 0x57, 0x2E), 1: (0x2E, 0x86, 0xAB), 2: (0xF3, 0xA7, 0x12)}
    for (x, y), kind in zip(w.bpos[0], w.btype):
        assert tuple(frame[pixel(x, y)]) == colours[int(kind)]


@pytest.mark.parametrize("options, culprit", [
    ({"render_mode": "ansi"}, "render_mode"),
    ({"max_cycles": 0}, "max_cycles"),
    ({"max_cycles": -3}, "max_cycles"),
    ({"max_cycles": 3001}, "max_cycles"),
    ({"max_cycles": 2.5}, "max_cycles"),
    ({"env_id": 11}, "environment 11"),
    ({"n_robots": 0}, "n_robots"),
    ({"n_robots": True}, "n_robots"),
    ({"model": "bogus"}, "model 'bogus'"),
    ({"model": {"walls": "torus"}}, "model"),
    ({"robots": 3}, "option 'robots'"),
])
def test_bad_options_are_named(options, culprit):
    for make in (parallel_env, env, raw_env):
        with pytest.raises(ValueError, match=culprit):
            make(**options)


@pytest.mark.parametrize("actions, culprit", [
    ({"robot_9": [0, 0, 1]}, "unknown agent 'robot_9'"),
    ({"robot_0": [0.5, 0.5]}, "action of robot_0"),
    ({"robot_1": [np.nan, 0.5, 0.5]}, "action of robot_1"),
    ({"robot_0": [0.5 + 1j, 0.5, 0.5]}, "action of robot_0"),     # not its real part
    ({"robot_0": np.array([1, 0, 0], complex)}, "action of robot_0"),
    ({"robot_0": {"move": 1}}, "action of robot_0"),
    ({"robot_0": object()}, "action of robot_0"),
    ({"robot_0": None}, "action of robot_0"),
    ({"robot_0": "abc"}, "action of robot_0"),
    ({"robot_0": [True, False, True]}, "action of robot_0"),
    ({"robot_0": [[1, 0], [0]]}, "action of robot_0"),
    ([0.5, 0.5, 0.5], "actions must be a dict"),
    (None, "actions must be a dict"),
    ("robot_0", "actions must be a dict"),
])
def test_bad_actions_are_named(actions, culprit):
    par = parallel_env(n_robots=2)
    par.reset(seed=0)
    with pytest.raises(ValueError, match=culprit):
        par.step(actions)
    assert par.world.t == 0 and par.agents  # a refused step changes nothing


def test_stepping_a_finished_episode_is_refused():
    par = parallel_env(n_robots=1, max_cycles=1)
    with pytest.raises(ValueError, match="reset"):
        par.step({})
    par.reset(seed=0)
    par.step({"robot_0": [0, 0, 0]})
    with pytest.raises(ValueError, match="reset"):
        par.step({"robot_0": [0, 0, 0]})


def test_the_examples_of_the_docs_run_and_draw_the_committed_frame(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", (DOCS / "pettingzoo.md").read_text(), re.S)
    assert len(blocks) == 3
    monkeypatch.chdir(tmp_path)
    (tmp_path / "docs").mkdir()
    for block in blocks:
        exec(compile(block, "docs/pettingzoo.md", "exec"), {})
    drawn = np.asarray(Image.open(tmp_path / "docs" / "pettingzoo-frame.png"))
    committed = np.asarray(Image.open(DOCS / "pettingzoo-frame.png"))
    assert drawn.shape == committed.shape == (368, 336, 3)
    title_band = FRAME_HEIGHT - MARGIN - ARENA_PIXELS
    assert np.array_equal(drawn[title_band:], committed[title_band:]), \
        "docs/pettingzoo-frame.png is out of date: rerun the last example of docs/pettingzoo.md"


def test_the_docs_name_every_preset():
    text = (DOCS / "pettingzoo.md").read_text()
    row = next(line for line in text.splitlines() if line.startswith("| `model` |"))
    missing = [name for name in (*MODELS, PREFERRED) if f"`{name}`" not in row]
    assert not missing, f"docs/pettingzoo.md: the model option does not name {missing}"
