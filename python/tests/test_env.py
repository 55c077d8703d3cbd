"""The environment: greedy through it is the greedy plugin's run; the mask is the engine's rule;
PettingZoo's api_test checks; determinism under reset(seed)."""
import sys

import numpy as np
import pytest

import seqalloc
from seqalloc.env import PipelineEnv, ResetNeeded

sys.path.insert(0, str(__import__("conftest").ROOT / "examples" / "python"))
from greedy import Greedy  # noqa: E402


def play(env, choose):
    """One episode; returns the number of agent steps."""
    steps = 0
    for agent in env.agent_iter():
        obs, _, term, trunc, info = env.last()
        if term or trunc:
            env.step(None)
            continue
        env.step(choose(obs, info))
        steps += 1
    return steps


@pytest.mark.parametrize("comm", ["ideal", "chain"])
def test_python_greedy_through_env_is_the_greedy_plugin(case1, comm):
    sc = case1.with_(comm=comm)
    want = seqalloc.run(sc, policy="greedy", runs=20)
    env = PipelineEnv(sc)
    g = Greedy()
    got = []
    for run in range(20):
        env.reset(options={"run": run})
        play(env, lambda obs, info: g.act(info["observation"]))
        r = env.result()
        got.append((run, r["completion_time"], r["trace_hash"], r["decisions"],
                    r["instance_bound"]))
    # The proven bound of each run is the one `seqalloc run` stored (lower_bound `instance`).
    expect = list(zip(want.run_number, want.completion_time, want.trace_hash, want.decisions,
                      want.bound_instance))
    assert got == expect
    assert all(c >= b for _, c, _, _, b in got)


def test_mask_is_exactly_what_the_engine_accepts():
    """Random agents that also try masked actions: the engine refuses an action exactly when
    the mask forbids it (its refusal counter moves), on 200 episodes of 2-9 robots, k 1-6."""
    rng = np.random.default_rng(5)
    episodes = 0
    for robots in range(2, 10):
        for k in range(1, 7):
            for rep in range(4 if k <= 2 else 5):
                sc = seqalloc.Scenario(robots=robots, comm_range=3.0 * k, segments=int(rng.integers(8, 40)),
                                       seed=int(rng.integers(1, 1000)))
                env = PipelineEnv(sc)
                env.reset(options={"run": rep})
                n = env.action_space(None).n
                assert n == 2 * (k + 1)

                def choose(obs, info):
                    mask = obs["action_mask"]
                    assert mask.dtype == np.int8 and mask.shape == (n,)
                    assert mask.any(), "a deciding robot always has an action the engine accepts (hold)"
                    if rng.random() < 0.3:
                        return int(rng.integers(n))
                    return int(rng.choice(np.flatnonzero(mask)))

                refused = 0
                for agent in env.agent_iter():
                    obs, _, term, trunc, _ = env.last()
                    if term or trunc:
                        env.step(None)
                        continue
                    a = choose(obs, None)
                    before = env.result()["invalid_actions"]
                    env.step(a)
                    moved = env.result()["invalid_actions"] - before
                    assert moved == (0 if obs["action_mask"][a] else 1)
                    refused += moved
                r = env.result()
                assert r["status"] == "ok", (robots, k)
                assert r["invalid_actions"] == refused
                episodes += 1
    assert episodes >= 200


def test_api_conformance(case1):
    """The checks of PettingZoo's api_test, done here too (the real one, with ../shared/pydeps,
    is in test_pettingzoo_real.py)."""
    env = PipelineEnv(case1.with_(segments=40), render_mode="ansi")
    env.reset(seed=3)
    assert env.agents == env.possible_agents and env.num_agents == case1.robots
    for a in env.possible_agents:
        space = env.observation_space(a)
        assert space.contains(env.observe(a)), a
        assert env.action_space(a).contains(0) and not env.action_space(a).contains(env.action_space(a).n)
    seen_done = False
    total = {a: 0.0 for a in env.possible_agents}
    accumulated = {a: 0.0 for a in env.possible_agents}  # the rewards dicts since a's last step
    while env.agents:
        agent = env.agent_selection
        assert agent in env.agents
        obs, rew, term, trunc, info = env.last()
        assert (obs["action_mask"] == env.observe(agent)["action_mask"]).all()
        # As api_test: last() is the sum of the rewards dicts since the agent's previous step
        # (a dead step that left its rewards in place counted them again).
        assert rew == env._cumulative_rewards[agent] == accumulated[agent]
        accumulated[agent] = 0.0
        assert term == env.terminations[agent] and trunc == env.truncations[agent]
        assert info is env.infos[agent]
        assert env.observation_space(agent).contains(obs)
        total[agent] += rew
        if term or trunc:
            seen_done = True
            before = list(env.agents)
            env.step(None)
            for a, r in env.rewards.items():
                accumulated[a] += r
            assert agent not in env.agents and len(env.agents) == len(before) - 1
            continue
        assert not seen_done, "no live agent after the first termination"
        for other in env.agents:
            if other != agent:
                assert not env.observe(other)["action_mask"].any(), "only the decider may act"
        assert set(env.rewards) == set(env.agents)
        env.step(env.action_space(agent).sample(obs["action_mask"]))
        for a, r in env.rewards.items():
            accumulated[a] += r
    result = env.result()
    # Rewards are r = x + eta: every robot walks n_s segments, every task unit is worked once.
    assert sum(total.values()) == pytest.approx(case1.robots * 40 + result["total_load"])
    assert isinstance(env.render(), str)
    with pytest.raises(ValueError):
        env.reset()
        env.step(10 ** 6)


def test_determinism_under_reset_seed(case1):
    sc = case1.with_(segments=60)

    def episode(env, seed):
        env.reset(seed=seed)
        rng = np.random.default_rng(11)
        trace = []
        play(env, lambda obs, info: trace.append(obs["observation"].tobytes()) or
             int(rng.choice(np.flatnonzero(obs["action_mask"]))))
        return trace, env.result()["trace_hash"]

    a = episode(PipelineEnv(sc), 4)
    b = episode(PipelineEnv(sc), 4)
    c = episode(PipelineEnv(sc), 5)
    assert a == b
    assert a[1] != c[1]


def test_observation_is_the_dqn_encoding(case1):
    env = PipelineEnv(case1)
    env.reset()
    obs = env.observe(env.agent_selection)["observation"]
    k = case1.reach
    assert obs.dtype == np.float32 and obs.shape == (3 * k + 4,)
    # At the start every robot stands on segment 0: nobody ahead or behind by position...
    full = env.infos[env.agent_selection]["observation"]
    assert full.position == 0 and len(full.robots) == case1.robots
    assert full.task_status.shape == (case1.segments + 1,)
    # ... and the k segments ahead of segment 0 are free tasks at their prior (÷ mu_h).
    assert obs[4 + k + 1] == pytest.approx(full.expected_load(1) / case1.info["mu_high"], rel=1e-6)


def test_bad_steps_are_value_errors(case1):
    env = PipelineEnv(case1.with_(segments=10))
    with pytest.raises(ResetNeeded, match="reset"):  # before the first reset (test_edges.py)
        env.step(0)
    env.reset()
    for bad in (10 ** 30, -1, 1.0, True, None, "0"):
        with pytest.raises(ValueError, match="action index"):
            env.step(bad)
    env.step(np.int64(0))  # numpy integers are actions
    play(env, lambda obs, info: int(obs["action_mask"].argmax()))
    assert not env.agents
    with pytest.raises(ValueError, match="reset"):
        env.step(None)


def greedy_episode(env, g):
    """Python's Algorithm 1 through the environment, one episode: per agent its decisions, its
    end (terminated, truncated), and the number of its actions the engine refused."""
    decisions, ends, refused = dict.fromkeys(env.possible_agents, 0), {}, 0
    for agent in env.agent_iter():
        obs, _, term, trunc, info = env.last()
        if term or trunc:
            ends[agent] = (term, trunc)
            env.step(None)
            continue
        decisions[agent] += 1
        env.step(g.act(info["observation"]))
        refused += bool(env.infos.get(agent, {}).get("rejected"))
    return decisions, ends, refused


@pytest.mark.parametrize("keys", [dict(comm="ideal"),
                                  dict(comm="chain", loss_model="bernoulli", loss_rate=0.9)],
                         ids=["ideal", "chain_loss"])
def test_max_cycles_hands_truncated_robots_to_the_base_policy(case1, keys):
    """max_cycles per agent: with m the fewest decisions a robot makes in greedy's run, the
    robots that decide more often are truncated after m decisions and the estimator (greedy)
    decides for them from then on, so Algorithm 1 in Python for the agents gives the greedy
    plugin's run: trace hash, completion time, decisions and refusals (those of the base
    policy's proposals too: the lossy chain has some) as `seqalloc run` stores them."""
    sc = case1.with_(**keys)
    want = seqalloc.run(sc, policy="greedy", runs=10)
    g, truncated, base_refused = Greedy(), 0, 0
    for run, w in enumerate(want.itertuples()):
        env = PipelineEnv(sc)
        env.reset(options={"run": run})
        full, _, _ = greedy_episode(env, g)
        m = min(full.values())
        env = PipelineEnv(sc, max_cycles=m)
        env.reset(options={"run": run})
        got, ends, refused = greedy_episode(env, g)
        r = env.result()
        assert (r["trace_hash"], r["completion_time"], r["decisions"], r["invalid_actions"]) == (
            w.trace_hash, w.completion_time, w.decisions, w.invalid_actions), run
        for a, n in full.items():
            assert got[a] == min(n, m)
            assert ends[a] == ((False, True) if n > m else (True, False)), (run, a)
        truncated += sum(n > m for n in full.values())
        base_refused += r["invalid_actions"] - refused
    assert truncated >= 20
    assert base_refused > 0 if keys["comm"] == "chain" else base_refused == 0


def test_max_cycles_every_agent_truncated_stops_the_run(case1):
    env = PipelineEnv(case1.with_(segments=40), max_cycles=3)
    rng = np.random.default_rng(3)
    for episode in range(3):
        env.reset()
        counts, truncated = dict.fromkeys(env.possible_agents, 0), []
        for agent in env.agent_iter():
            obs, _, term, trunc, info = env.last()
            if term or trunc:
                assert trunc and not term and "observation" not in info
                # The state it would decide in (its last decision's next state), no action.
                assert not obs["action_mask"].any() and obs["observation"].any()
                assert np.array_equal(obs["observation"], env._engine.state())
                assert counts[agent] == 3
                truncated.append(agent)
                env.step(None)
                assert agent not in env.agents and agent not in env.rewards
                continue
            counts[agent] += 1
            env.step(int(rng.choice(np.flatnonzero(obs["action_mask"]))))
        assert sorted(truncated) == sorted(env.possible_agents) and not env.agents
        r = env.result()
        assert r["tasks_done"] < 40 and r["decisions"] >= 3 * case1.robots  # cut short
        assert not env._engine.ended
    with pytest.raises(ValueError, match="max_cycles"):
        PipelineEnv(case1, max_cycles=0)
    with pytest.raises(TypeError, match="max_cycles"):
        PipelineEnv(case1, max_cycles=2.5)
    with pytest.raises(ValueError, match="needs an estimator"):
        PipelineEnv(case1, max_cycles=3, estimator=None)
    PipelineEnv(case1, estimator=None)  # without max_cycles no base policy is needed
