"""The real PettingZoo and Gymnasium conformance tests against PipelineEnv: pettingzoo.test's
api_test, seed_test, max_cycles_test and render_test, and gymnasium's space checks, for ideal,
chain, ALOHA with loss, robot failures and 2-9 robots, bare and wrapped with PettingZoo's
OrderEnforcingWrapper and AssertOutOfBoundsWrapper. The packages are the unchanged ones of
<repo>/../shared/pydeps (or $SEQALLOC_PYDEPS), put on sys.path by conftest.py; without them the
module is skipped with the reason."""
import functools
import types

import numpy as np
import pytest

from conftest import PYDEPS

if PYDEPS is None:
    pytest.skip("the real PettingZoo and Gymnasium are not there: put shared/pydeps beside the "
                "repository (<repo>/../shared/pydeps) or set SEQALLOC_PYDEPS to its folder "
                "(shared/pydeps/README.md; needs python3-cloudpickle, python3-typing-extensions)",
                allow_module_level=True)

try:
    import gymnasium
    import pettingzoo
except ImportError as e:  # what they need from Debian (scripts/setup.sh)
    pytest.skip(f"the real PettingZoo and Gymnasium of {PYDEPS} do not import ({e}): they need "
                "python3-cloudpickle and python3-typing-extensions", allow_module_level=True)
from gymnasium.utils.passive_env_checker import (check_action_space, check_obs,  # noqa: E402
                                                 check_observation_space)
from pettingzoo.test import api_test, max_cycles_test, render_test, seed_test  # noqa: E402
from pettingzoo.utils.wrappers import AssertOutOfBoundsWrapper, OrderEnforcingWrapper  # noqa: E402

import seqalloc  # noqa: E402
import seqalloc.env  # noqa: E402
from seqalloc.env import PipelineEnv  # noqa: E402

# Short pipelines so that every api_test (num_agents x 1000 agent steps) plays whole episodes
# to their end (terminations, dead steps) and several episodes fit in the CI budget.
SCENARIOS = {
    "ideal": dict(segments=40),
    "chain": dict(segments=40, comm="chain"),
    "aloha_loss": dict(segments=40, comm="aloha", loss_model="bernoulli", loss_rate=0.2),
    "failures": dict(segments=40, mtbf=60, repair=0),
    **{f"robots_{n}": dict(segments=24, robots=n, seed=n) for n in range(2, 10)},
}
# api_test resets with options={"options": 1} (ignored with a warning), and advises a Box or
# Discrete observation (ours is PettingZoo's action-mask Dict of a Box and a mask).
pytestmark = [pytest.mark.filterwarnings("ignore:options. 'options'. not an option of reset"),
              pytest.mark.filterwarnings("ignore:Observation space for each agent probably"),
              pytest.mark.filterwarnings("ignore:Observation is not a NumPy array")]


def make(name, **kw):
    return PipelineEnv(seqalloc.Scenario(**SCENARIOS[name]), **kw)


def wrapped(name, **kw):
    return OrderEnforcingWrapper(AssertOutOfBoundsWrapper(make(name, **kw)))


def test_the_real_classes_are_used():
    assert seqalloc.env._Base is pettingzoo.AECEnv
    env = make("ideal")
    assert isinstance(env, pettingzoo.AECEnv)
    assert isinstance(env.action_space("robot_0"), gymnasium.spaces.Discrete)
    assert isinstance(env.observation_space("robot_0"), gymnasium.spaces.Dict)
    assert issubclass(seqalloc.env.ResetNeeded, gymnasium.error.ResetNeeded)


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("wrap", [make, wrapped], ids=["bare", "wrapped"])
def test_api_test(name, wrap):
    env = wrap(name)
    for i, a in enumerate(env.possible_agents):
        env.action_space(a).seed(100 + i)
    api_test(env, num_cycles=1000)


@pytest.mark.parametrize("name", SCENARIOS)
def test_seed_test(name):
    # Two identical runs give equal infos: the Observation and its Robots compare by value.
    seed_test(functools.partial(make, name), num_cycles=500)
    seed_test(functools.partial(wrapped, name), num_cycles=500)


def test_infos_compare_by_value():
    a, b = make("chain"), make("chain")
    a.reset(seed=7)
    b.reset(seed=7)
    oa, ob = a.infos[a.agent_selection]["observation"], b.infos[b.agent_selection]["observation"]
    assert oa is not ob and oa == ob and oa.robots == ob.robots and oa.me == ob.me
    a.step(int(np.flatnonzero(a.last()[0]["action_mask"])[-1]))
    assert a.infos[a.agent_selection]["observation"] != ob
    assert oa != "not an observation" and oa.me != 3


@pytest.mark.parametrize("name", ["ideal", "chain", "aloha_loss", "failures", "robots_9"])
@pytest.mark.parametrize("max_cycles", [1, 5])
@pytest.mark.parametrize("wrap", [make, wrapped], ids=["bare", "wrapped"])
def test_api_test_with_max_cycles(name, max_cycles, wrap):
    """Agents truncated one by one (max_cycles) while the others go on: api_test's checks
    (agents removed, rewards dicts, no agent back) hold through the handovers to the base
    policy."""
    env = wrap(name, max_cycles=max_cycles)
    for i, a in enumerate(env.possible_agents):
        env.action_space(a).seed(200 + i)
    api_test(env, num_cycles=1000)


class DecisionCycles(pettingzoo.ParallelEnv):
    """max_cycles_test's parallel half. Robots decide at different times, so there is no
    parallel form of this environment (is_parallelizable: False, docs/python.md); this view
    exists for the test only: parallel step c gives each robot the action for its decisions
    up to its c-th (used when it decides, however late), and runs the AEC environment, dead
    steps included, until the robot to decide next has decided c times already. With
    max_cycles = c that robot is truncated, so step max_cycles ends every agent."""

    def __init__(self, aec):
        self.aec = aec
        self.possible_agents = aec.possible_agents
        self.metadata = aec.metadata

    def observation_space(self, agent):
        return self.aec.observation_space(agent)

    def action_space(self, agent):
        return self.aec.action_space(agent)

    def reset(self, seed=None, options=None):
        self.aec.reset(seed=seed, options=options)
        self.agents, self.cycle = list(self.aec.agents), 0
        self.decided = dict.fromkeys(self.agents, 0)
        return {a: self.aec.observe(a) for a in self.agents}, dict(self.aec.infos)

    def step(self, actions):
        self.cycle += 1
        aec = self.aec
        rewards = dict.fromkeys(aec.agents, 0.0)
        ended = {a: (False, False) for a in aec.agents}
        infos = {}
        while aec.agents:
            agent = aec.agent_selection
            if aec.terminations[agent] or aec.truncations[agent]:
                ended[agent] = (aec.terminations[agent], aec.truncations[agent])
                infos[agent] = dict(aec.infos[agent])
                aec.step(None)
            elif self.decided[agent] < self.cycle:
                aec.step(actions[agent])
                self.decided[agent] += 1
            else:
                break
            for a, r in aec.rewards.items():
                rewards[a] += r
        infos.update((a, dict(aec.infos[a])) for a in aec.agents)
        self.agents = list(aec.agents)
        return ({a: aec.observe(a) for a in ended}, rewards,
                {a: t for a, (t, _) in ended.items()}, {a: t for a, (_, t) in ended.items()},
                infos)


def seeded(env, seed=5):
    for i, a in enumerate(env.possible_agents):
        env.action_space(a).seed(seed + i)
    return env


@pytest.mark.parametrize("name", SCENARIOS)
def test_max_cycles_test(name):
    """The real max_cycles_test passes, all of it: the parallel view is truncated after
    exactly max_cycles parallel steps, and in the AEC environment every agent (the maximum and
    the median) steps max_cycles + 1 times: max_cycles decisions, then the dead step of its
    truncation (per agent: the estimator decides for it from then on)."""
    mod = types.SimpleNamespace(
        env=lambda max_cycles: seeded(make(name, max_cycles=max_cycles)),
        parallel_env=lambda max_cycles: DecisionCycles(seeded(make(name, max_cycles=max_cycles))))
    max_cycles_test(mod)


@pytest.mark.parametrize("name", ["ideal", "aloha_loss", "failures"])
def test_render_test(name):
    render_test(functools.partial(make, name))


@pytest.mark.parametrize("name", SCENARIOS)
def test_gymnasium_space_checks(name):
    """Gymnasium's own checks of the spaces, and every observation of two episodes (random
    masked actions, then the last allowed one) inside its space."""
    env = make(name)
    check_observation_space(env.observation_space("robot_0"))
    check_action_space(env.action_space("robot_0"))
    for episode, seed in enumerate((1, 2)):
        env.reset(seed=seed)
        env.action_space("robot_0").seed(seed)
        for agent in env.agent_iter():
            obs, _, term, trunc, _ = env.last()
            space = env.observation_space(agent)
            check_obs(obs, space, "step")
            assert space.contains(obs), (agent, obs)
            for other in env.agents:
                assert space.contains(env.observe(other))
            if term or trunc:
                env.step(None)
            elif episode == 0:
                env.step(env.action_space(agent).sample(obs["action_mask"]))
            else:
                env.step(int(np.flatnonzero(obs["action_mask"])[-1]))
        assert env.result()["status"] in ("ok", "failed")


def test_independent_q_example_trains_through_the_wrapped_aec_api(root):
    """examples/python/independent_q.py for a few episodes (its measured run: docs/python.md)."""
    import sys
    sys.path.insert(0, str(root / "examples" / "python"))
    try:
        import independent_q
    finally:
        sys.path.pop(0)
    assert independent_q.OrderEnforcingWrapper is OrderEnforcingWrapper
    sc = seqalloc.Scenario(segments=40)
    learners, before, after, _ = independent_q.train(sc, episodes=4, eval_runs=2)
    assert set(learners) == set(PipelineEnv(sc).possible_agents)
    assert all(np.abs(q.w).sum() > 0 for q in learners.values())  # every robot learned
    assert 0 < before < 1e5 and 0 < after < 1e5
