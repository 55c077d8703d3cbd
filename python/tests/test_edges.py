"""Python edges: calls before reset(), argument types and ranges (seed, run, agent, mask,
render_mode, scenario keys, file names); each refused with an exception naming the argument."""
import numpy as np
import pytest

import seqalloc
from seqalloc import spaces
from seqalloc.env import PipelineEnv, ResetNeeded


@pytest.fixture()
def env():
    return PipelineEnv(seqalloc.Scenario(segments=30))


def test_calls_before_reset_raise_reset_needed(env):
    calls = {"result()": env.result, "last()": env.last, "observe()": lambda: env.observe("robot_0"),
             "state()": env.state, "step()": lambda: env.step(0)}
    for name, call in calls.items():
        with pytest.raises(ResetNeeded, match=r"reset\(\) needs to be called first") as e:
            call()
        assert isinstance(e.value, RuntimeError)
        assert name in str(e.value)
    env.reset()
    assert env.result()["decisions"] == 0  # answers once an episode started
    assert env.observe("robot_0")["action_mask"].shape == (env.action_space(None).n,)


@pytest.mark.parametrize("seed", [1.9, "7", True, np.bool_(True), 2.0, [1]])
def test_seed_must_be_an_integer(seed):
    sc = seqalloc.Scenario(segments=30)
    with pytest.raises(TypeError, match="seed"):
        PipelineEnv(sc, seed=seed)
    with pytest.raises(TypeError, match="seed"):
        PipelineEnv(sc).reset(seed=seed)


@pytest.mark.parametrize("seed", [-1, 2 ** 63])
def test_seed_out_of_range(seed):
    with pytest.raises(ValueError, match=r"seed = .*\[0, 9223372036854775807\]"):
        PipelineEnv(seqalloc.Scenario(segments=30)).reset(seed=seed)


def test_integer_seeds_and_runs_are_taken(env):
    env.reset(seed=np.int64(3), options={"run": np.int32(2)})
    assert env.run == 2
    fresh = PipelineEnv(seqalloc.Scenario(segments=30))
    fresh.reset(seed=3, options={"run": 2})
    assert env.result()["trace_hash"] == fresh.result()["trace_hash"]
    env.reset(options={"run": 2 ** 62})  # the last run number `seqalloc run` gives
    assert env.run == 2 ** 62


@pytest.mark.parametrize("options, error, field", [
    ({"run": 2 ** 63}, ValueError, r"options\['run'\] = .*\[0, 4611686018427387904\]"),
    ({"run": -1}, ValueError, r"options\['run'\]"),
    ({"run": 1.5}, TypeError, r"options\['run'\]"),
    ({"run": "3"}, TypeError, r"options\['run'\]"),
    ({"run": True}, TypeError, r"options\['run'\]"),
    (5, TypeError, r"options: a dict"),
])
def test_reset_options_are_checked(env, options, error, field):
    with pytest.raises(error, match=field):
        env.reset(options=options)


def test_unknown_reset_options_are_ignored_with_a_warning(env):
    """Gymnasium's options are free-form: PettingZoo's api_test resets with {"options": 1}."""
    with pytest.warns(UserWarning, match=r"options: 'runs': not an option of reset .*ignored"):
        env.reset(options={"runs": 3})
    assert env.run == 0
    env.reset(seed=4, options={"run": 2})
    with pytest.warns(UserWarning, match="'options'"):
        env.reset(seed=0, options={"options": 1})
    assert env.run == 0


def test_observe_an_agent_that_does_not_exist(env):
    env.reset()
    for agent in ("robot_99", "robot_-1", None, 0, ["robot_0"]):
        with pytest.raises(ValueError, match=r"observe\(.*\): not an agent"):
            env.observe(agent)


def test_render_mode_is_checked():
    sc = seqalloc.Scenario(segments=30)
    for mode in ("bogus", "rgb_array", 1):
        with pytest.raises(ValueError, match="render_mode"):
            PipelineEnv(sc, render_mode=mode)
    PipelineEnv(sc, render_mode="ansi")


@pytest.mark.skipif(spaces.REAL_GYMNASIUM, reason="Gymnasium's own Discrete is used")
def test_sample_refuses_a_mask_of_the_wrong_size_or_with_no_action():
    d = spaces.Discrete(4)
    for mask, error, what in [(np.zeros(4, np.int8), ValueError, "allows no action"),
                              (np.ones(3, np.int8), ValueError, r"shape \(3,\): must be \(4,\)"),
                              (np.ones(5, np.int8), ValueError, "shape"),
                              (np.ones((2, 4), np.int8), ValueError, "shape"),
                              (np.array([0, 2, 0, 0], np.int8), ValueError, "0 or 1"),
                              (np.ones(4), TypeError, "dtype float64"),
                              ("1111", TypeError, "mask"), (7, TypeError, "mask")]:
        with pytest.raises(error, match=what):
            d.sample(mask)
    assert d.sample(np.array([0, 0, 1, 0], np.int8)) == 2
    assert d.sample([False, True, False, False]) == 1


def test_scenario_from_file_needs_a_file_name():
    with pytest.raises(TypeError, match="path: a scenario file name, not None"):
        seqalloc.Scenario.from_file(None)
    with pytest.raises(ValueError, match="path: an empty file name"):
        seqalloc.Scenario.from_file("")
    with pytest.raises(TypeError, match="path"):
        seqalloc.Scenario.from_file(3)


def test_scenario_keys_take_numbers_or_text():
    sc = seqalloc.Scenario(segments=30)
    for value in (None, [7], (7,), {"n": 7}, object()):
        with pytest.raises(TypeError, match="robots = .*: scenario keys take numbers or text"):
            sc.with_(robots=value)
        with pytest.raises(TypeError, match="robots"):
            seqalloc.Scenario(robots=value)
    with pytest.raises(ValueError, match="robots = True"):
        sc.with_(robots=True)
    assert sc.with_(robots=np.int64(7)).robots == 7
    assert sc.with_(robots="7").robots == 7
    assert sc.with_(alpha=np.float32(0.5)).params()["alpha"] == sc.with_(alpha=0.5).params()["alpha"]


def test_a_reset_in_the_middle_of_an_episode_starts_the_run_afresh():
    """Episode r is run r whatever came before: a reset after a few steps gave another run
    (the decision round under way was carried into the new episode)."""
    def play(env):
        for _ in env.agent_iter():
            obs, _, term, trunc, _ = env.last()
            env.step(None if term or trunc else int(np.flatnonzero(obs["action_mask"])[-1]))
        return env.result()["trace_hash"], env.result()["completion_time"]

    sc = seqalloc.Scenario(segments=30)
    for comm in ("ideal", "chain"):
        fresh = PipelineEnv(sc, comm=comm)
        fresh.reset(seed=3, options={"run": 2})
        want = play(fresh)
        env = PipelineEnv(sc, comm=comm)
        for steps in (1, 3):
            env.reset(seed=3, options={"run": 2})
            for _ in range(steps):
                env.step(int(np.flatnonzero(env.last()[0]["action_mask"])[0]))
            env.reset(seed=3, options={"run": 2})
            assert play(env) == want, (comm, steps)
