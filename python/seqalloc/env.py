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
max_cycles=N truncates each robot on its own: a robot that has decided N times is truncated
when it is to decide again, and from then on the estimator (the base policy) decides for it
inside step(), until every agent is truncated or the run ends.
"""
import numpy as np

from . import Scenario, _as_scenario, _core
from .spaces import Box, Dict, Discrete

try:  # pragma: no cover - PettingZoo is not a Debian package here
    from pettingzoo import AECEnv as _Base
except ImportError:
    _Base = object

try:  # pragma: no cover - Gymnasium is not a Debian package here
    from gymnasium.error import ResetNeeded as _GymResetNeeded
    _RESET_BASES = (_GymResetNeeded, RuntimeError)
except ImportError:
    _RESET_BASES = (RuntimeError,)

RENDER_MODES = (None, "ansi", "human")
MAX_SEED = 2 ** 63 - 1  # the scenario key `seed`
MAX_RUN = 2 ** 62       # the run numbers `seqalloc run` gives (training runs are 2^63 and up)


class ResetNeeded(*_RESET_BASES):
    """A call that needs an episode (observe, last, step, state, result, render) before the first
    reset(): Gymnasium's ResetNeeded (a RuntimeError here, also gymnasium.error.ResetNeeded
    when Gymnasium is importable)."""


def _whole(field, value, hi):
    """`value` as an int in [0, hi]: an int or numpy integer, not bool, float or text."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{field} = {value!r}: a whole number in [0, {hi}], not "
                        f"{type(value).__name__}")
    if not 0 <= int(value) <= hi:
        raise ValueError(f"{field} = {value!r}: must be a whole number in [0, {hi}]")
    return int(value)


class PipelineEnv(_Base):
    metadata = {"name": "seqalloc_pipeline_v0", "render_modes": ["ansi", "human"], "is_parallelizable": False}

    def __init__(self, scenario, seed=None, comm=None, estimator="greedy", render_mode=None,
                 max_cycles=None):
        """`scenario`: a seqalloc.Scenario or a scenario file; `seed`: the scenario seed of the
        episodes (default the scenario's); `comm`: ideal | chain | aloha (default the
        scenario's); `estimator`: the policy plugin that estimates the actions that did not
        arrive under a protocol (the robots' shared base policy); `max_cycles`: PettingZoo's
        cap on the steps of each agent, here its decisions: a robot that has decided max_cycles
        times is truncated when it is to decide again (its dead step removes it), and the
        estimator decides for it from then on, until every agent is truncated (the run stops
        there) or the run ends (None: no cap, the scenario's time cap alone)."""
        if max_cycles is not None:
            max_cycles = _whole("max_cycles", max_cycles, MAX_RUN)
            if max_cycles < 1:
                raise ValueError(f"max_cycles = {max_cycles}: must be a whole number in "
                                 f"[1, {MAX_RUN}] or None")
            if not estimator:
                raise ValueError(f"max_cycles = {max_cycles} needs an estimator, the base policy "
                                 "that decides for the truncated robots (estimator = "
                                 f"{estimator!r})")
        self.max_cycles = max_cycles
        if render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode = {render_mode!r}: must be None, 'ansi' or 'human'")
        if estimator is not None and not isinstance(estimator, str):
            raise TypeError(f"estimator = {estimator!r}: a policy name, not "
                            f"{type(estimator).__name__}")
        sc = _as_scenario(scenario)
        if comm is not None:
            sc = sc.with_(comm=comm)
        self.scenario = sc
        self.render_mode = render_mode
        self._seed = sc.seed if seed is None else _whole("seed", seed, MAX_SEED)
        self._engine = _core.Engine(sc._core, estimator or "", base=max_cycles is not None)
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
        self._started = False

    def observation_space(self, agent):
        return self._obs_space

    def action_space(self, agent):
        return self._act_space

    def reset(self, seed=None, options=None):
        """Next episode: run 0, 1, 2, ... of the seed; reset(seed=S) starts again at run 0 of S;
        options={"run": r} picks run r (0 <= r <= 2^62, the runs `seqalloc run` gives); other
        keys are ignored with a warning."""
        if seed is not None:
            seed = _whole("seed", seed, MAX_SEED)
        run = None
        if options is not None:
            if not hasattr(options, "keys"):
                raise TypeError(f"options: a dict such as {{'run': 3}}, not "
                                f"{type(options).__name__}")
            unknown = [k for k in options.keys() if k != "run"]
            if unknown:  # Gymnasium's options are free-form (PettingZoo's api_test passes one)
                import warnings
                warnings.warn(f"options: {unknown[0]!r}: not an option of reset (known: run); "
                              "ignored", stacklevel=2)
            if "run" in options:
                run = _whole("options['run']", options["run"], MAX_RUN)
        if seed is not None:
            self._seed = seed
            self._next_run = 0
        if run is not None:
            self._next_run = run
        if self._next_run > MAX_RUN:
            raise ValueError(f"reset: run {self._next_run} is past the last run number {MAX_RUN} "
                             "(pick one with options={'run': r})")
        self.run = self._next_run
        self._next_run += 1
        self._engine.reset(self._seed, self.run)
        self._started = True
        self.agents = list(self.possible_agents)
        self.rewards = {a: 0.0 for a in self.agents}
        self._cumulative_rewards = {a: 0.0 for a in self.agents}
        self.terminations = {a: False for a in self.agents}
        self.truncations = {a: False for a in self.agents}
        self.infos = {a: {} for a in self.agents}
        self._last_state = {a: self._zero_state for a in self.agents}
        self._decisions = dict.fromkeys(self.agents, 0)
        self._handed = [False] * len(self.possible_agents)  # truncated: the base policy decides
        self._over = False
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
        self._last_state[agent] = state
        if self.max_cycles is not None and self._decisions[agent] >= self.max_cycles:
            # PettingZoo's max_cycles, per agent: it sees the state it would decide in (the
            # next state of its last decision) with an all-zero mask; its dead step hands it
            # to the base policy.
            self.truncations[agent] = True
            self._mask = self._zero_mask
            return
        self._mask = mask
        self.infos[agent]["observation"] = observation

    def _finish(self):
        result = self._engine.result()
        self._over = True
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

    def _need_reset(self, call):
        if not self._started:
            raise ResetNeeded(f"PipelineEnv.{call}: reset() needs to be called first "
                              "(no episode yet)")

    def observe(self, agent):
        self._need_reset("observe()")
        if not isinstance(agent, str) or agent not in self.agent_name_mapping:
            raise ValueError(f"observe({agent!r}): not an agent of this environment "
                             f"({self.possible_agents[0]} ... {self.possible_agents[-1]})")
        if agent == self.agent_selection and not self._over:
            return {"observation": self._state, "action_mask": self._mask}
        return {"observation": self._last_state.get(agent, self._zero_state),
                "action_mask": self._zero_mask}

    def last(self, observe=True):
        self._need_reset("last()")
        a = self.agent_selection
        return (self.observe(a) if observe else None, self._cumulative_rewards[a],
                self.terminations[a], self.truncations[a], self.infos[a])

    def step(self, action):
        self._need_reset("step()")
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
        self._decisions[agent] += 1
        rejected, rewards, index, state, mask, observation = self._engine.step_and_select(int(action))
        self.infos[agent] = {"rejected": rejected} if rejected else {}
        self._next(rewards, index, state, mask, observation)

    def _next(self, rewards, index, state, mask, observation):
        """After a step: the base policy decides for the truncated robots (max_cycles) up to
        the next decision of an agent; each agent is credited its rewards, a truncated robot's
        go with it; that agent is selected, or the episode ends."""
        if index >= 0 and self._handed[index]:
            more, index, state, mask, observation = self._engine.base_step(self._handed)
            rewards = more if rewards is None else [a + b for a, b in zip(rewards, more)]
        names, cumulative = self.agent_name_mapping, self._cumulative_rewards
        for a in self.agents:
            r = rewards[names[a]] if rewards is not None else 0.0
            self.rewards[a] = r
            cumulative[a] += r
        if index < 0:
            self._finish()
        else:
            self._selected(index, state, mask, observation)

    def _dead_step(self, agent):
        self.agents.remove(agent)
        del self.rewards[agent], self._cumulative_rewards[agent]
        del self.terminations[agent], self.truncations[agent], self.infos[agent]
        # As PettingZoo's _was_dead_step: the rewards dict is what the last step gave, so a
        # finished agent's last rewards are not counted again at every step(None).
        for a in self.rewards:
            self.rewards[a] = 0.0
        if self._over or not self.agents:  # the run ended, or every agent is truncated
            self._over = True
            self.agent_selection = self.agents[0] if self.agents else None
            return
        # A robot truncated by max_cycles: the base policy decides for it from now on, first
        # its pending decision.
        index = self.agent_name_mapping[agent]
        self._handed[index] = True
        self._next(None, index, None, None, None)

    def agent_iter(self, max_iter=2 ** 63):
        """Yields agent_selection until every agent is gone (PettingZoo's AECIterable)."""
        for _ in range(max_iter):
            if not self.agents:
                return
            yield self.agent_selection

    def result(self):
        """The run's figures (completion time, trace hash, counters); final once it ended."""
        self._need_reset("result()")
        return self._engine.result()

    def render(self):
        """render_mode "ansi": the state as text (returned); "human": printed; None: a warning."""
        if self.render_mode is None:
            import warnings
            warnings.warn("PipelineEnv.render() without a render_mode: make it with render_mode='ansi'")
            return None
        self._need_reset("render()")
        text = self._engine.render()
        if self.render_mode == "human":
            print(text, end="")
            return None
        return text

    def close(self):
        pass

    def state(self):
        self._need_reset("state()")
        return self._state

    @property
    def num_agents(self):
        return len(self.agents)

    @property
    def max_num_agents(self):
        return len(self.possible_agents)
