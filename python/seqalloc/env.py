"""seqalloc.env.PipelineEnv — the pipeline as a multi-agent environment in PettingZoo's AEC form.

One agent step per robot decision, in the kernel's order (rear first within a decision round);
the simulated time between decisions passes inside step(). Episode i after construction (or
after reset(seed=S)) is run i of the scenario's seed S: the pipeline of `seqalloc run --seed S`
run i, so a policy's episodes compare run for run with the CLI's runs.

    from seqalloc.env import PipelineEnv
    env = PipelineEnv("scenarios/case1.ini")
    env.reset(seed=1)
    for agent in env.agent_iter():
        obs, reward, terminated, truncated, info = env.last()
        action = None if terminated or truncated else env.action_space(agent).sample(obs["action_mask"])
        env.step(action)

observe(agent) is {"observation": the Fig. 7 state (float32[3k + 4], the DQN plugin's
encoding), "action_mask": int8[2(k + 1)], 1 exactly for the actions the engine accepts now}.
An agent that is not deciding sees the state of its last decision and an all-zero mask. Action
i is (forward = i // 2, take_task = i % 2). A masked action is refused by the engine as a
policy's would be: the robot holds for a step, infos[agent]["rejected"] names the rule.
Reward: the paper's r = x + eta (§IV-C), 1 per segment moved and 1 per task unit worked,
credited when the hop ends and when the task completes: the DQN plugin's training rewards.
"""
import numpy as np

from . import Scenario, _as_scenario, _core
from .spaces import Box, Dict, Discrete

try:  # pragma: no cover - PettingZoo is not a Debian package here
    from pettingzoo import AECEnv as _Base
except ImportError:
    _Base = object


class PipelineEnv(_Base):
    metadata = {"name": "seqalloc_pipeline_v0", "render_modes": ["ansi", "human"], "is_parallelizable": False}

    def __init__(self, scenario, seed=None, comm=None, estimator="greedy", render_mode=None):
        """`scenario`: a seqalloc.Scenario or a scenario file; `seed`: the scenario seed of the
        episodes (default the scenario's); `comm`: ideal | chain | aloha (default the
        scenario's); `estimator`: the policy plugin that estimates the actions that did not
        arrive under a protocol (the robots' shared base policy)."""
        sc = _as_scenario(scenario)
        if comm is not None:
            sc = sc.with_(comm=comm)
        self.scenario = sc
        self.render_mode = render_mode
        self._engine = _core.Engine(sc._core, estimator or "")
        self._seed = sc.seed if seed is None else int(seed)
        self._next_run = 0
        n, k = sc.robots, sc.reach
        self.possible_agents = [f"robot_{i}" for i in range(n)]
        self.agent_name_mapping = {a: i for i, a in enumerate(self.possible_agents)}
        self._n_actions = 2 * (k + 1)
        size = self._engine.state_size
        self._obs_space = Dict({
            "observation": Box(-np.inf, np.inf, (size,), np.float32),
            "action_mask": Box(0, 1, (self._n_actions,), np.int8),
        })
        self._act_space = Discrete(self._n_actions)
        self._zero_state = np.zeros(size, dtype=np.float32)
        self._zero_mask = np.zeros(self._n_actions, dtype=np.int8)
        self.agents = []
        self.run = None

    def observation_space(self, agent):
        return self._obs_space

    def action_space(self, agent):
        return self._act_space

    def reset(self, seed=None, options=None):
        """Next episode: run 0, 1, 2, ... of the seed; reset(seed=S) starts again at run 0 of S;
        options={"run": r} picks run r."""
        if seed is not None:
            self._seed = int(seed)
            self._next_run = 0
        if options and "run" in options:
            self._next_run = int(options["run"])
        self.run = self._next_run
        self._next_run += 1
        self._engine.reset(self._seed, self.run)
        self.agents = list(self.possible_agents)
        self.rewards = {a: 0.0 for a in self.agents}
        self._cumulative_rewards = {a: 0.0 for a in self.agents}
        self.terminations = {a: False for a in self.agents}
        self.truncations = {a: False for a in self.agents}
        self.infos = {a: {} for a in self.agents}
        self._last_state = {a: self._zero_state for a in self.agents}
        self._select()

    def _select(self):
        e = self._engine
        if e.ended:
            self._finish()
            return
        self._selected(e.agent, e.state(), e.mask(), e.observation())

    def _selected(self, index, state, mask, observation):
        agent = self.possible_agents[index]
        self.agent_selection = agent
        self._state = state
        self._mask = mask
        self._last_state[agent] = state
        self.infos[agent]["observation"] = observation

    def _finish(self):
        result = self._engine.result()
        # ok and failed (a task lost to robot failures: the pipeline can never be finished) are
        # ends of the episode; timeout and stalled cut it short.
        timeout = result["status"] not in ("ok", "failed")
        for a in self.agents:
            self.terminations[a] = not timeout
            self.truncations[a] = timeout
            self.infos[a]["completion_time"] = result["completion_time"]
            self.infos[a]["result"] = result
            self.infos[a].pop("observation", None)
        self.agent_selection = self.agents[0] if self.agents else None

    def observe(self, agent):
        if agent == self.agent_selection and not self._engine.ended:
            return {"observation": self._state, "action_mask": self._mask}
        return {"observation": self._last_state.get(agent, self._zero_state),
                "action_mask": self._zero_mask}

    def last(self, observe=True):
        a = self.agent_selection
        return (self.observe(a) if observe else None, self._cumulative_rewards[a],
                self.terminations[a], self.truncations[a], self.infos[a])

    def step(self, action):
        if not self.agents:
            raise ValueError("step: no agent left (reset() starts an episode)")
        agent = self.agent_selection
        if self.terminations[agent] or self.truncations[agent]:
            if action is not None:
                raise ValueError(f"step({action!r}): {agent} is done; step it with None")
            self._dead_step(agent)
            return
        if type(action) is not int and (isinstance(action, (bool, np.bool_))
                                        or not isinstance(action, (int, np.integer))):
            raise ValueError(f"step({action!r}): an action index in [0, {self._n_actions - 1}]")
        if not 0 <= action < self._n_actions:
            raise ValueError(f"step({action!r}): an action index in [0, {self._n_actions - 1}]")
        self._cumulative_rewards[agent] = 0.0
        rejected, rewards, index, state, mask, observation = self._engine.step_and_select(int(action))
        cumulative = self._cumulative_rewards
        for a, r in zip(self.possible_agents, rewards):
            self.rewards[a] = r
            cumulative[a] += r
        self.infos[agent] = {"rejected": rejected} if rejected else {}
        if index < 0:
            self._finish()
        else:
            self._selected(index, state, mask, observation)

    def _dead_step(self, agent):
        self.agents.remove(agent)
        del self.rewards[agent], self._cumulative_rewards[agent]
        del self.terminations[agent], self.truncations[agent], self.infos[agent]
        self.agent_selection = self.agents[0] if self.agents else None

    def agent_iter(self, max_iter=2 ** 63):
        """Yields agent_selection until every agent is gone (PettingZoo's AECIterable)."""
        for _ in range(max_iter):
            if not self.agents:
                return
            yield self.agent_selection

    def result(self):
        """The run's figures (completion time, trace hash, counters); final once it ended."""
        return self._engine.result()

    def render(self):
        """render_mode "ansi": the state as text (returned); "human": printed; None: a warning."""
        if self.render_mode is None:
            import warnings
            warnings.warn("PipelineEnv.render() without a render_mode: make it with render_mode='ansi'")
            return None
        text = self._engine.render()
        if self.render_mode == "human":
            print(text, end="")
            return None
        return text

    def close(self):
        pass

    def state(self):
        return self._state

    @property
    def num_agents(self):
        return len(self.agents)

    @property
    def max_num_agents(self):
        return len(self.possible_agents)
