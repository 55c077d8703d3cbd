"""Independent learners through PettingZoo's AEC API: one linear Q-function per robot (numpy).

    PYTHONPATH=build/python:../shared/pydeps /usr/bin/python3 examples/python/independent_q.py \
        [scenario.ini] [episodes] [eval_runs]

Each robot learns its own Q(s, a) = W_a . [s, 1] on the Fig. 7 state, from its own rewards
(r = x + eta, what last() gives: the reward accumulated since its previous decision), with
SMDP targets r + gamma max_a' Q(s', a') over the allowed actions, gamma = 0.75 per decision
(the built-in trainer's), epsilon-greedy over the mask without hold (epsilon 0.2 -> 0.02), a normalised
semi-gradient step (the learning rate divided by |phi|^2) and rewards scaled by 0.1, less 0.5
per time step the decision took (the time it costs: without it a greedy learner that holds
earns as much as one that works, and holds until the time cap). The
episodes are runs 0, 1, 2, ... of seed 12345; the greedy policy is evaluated on runs 0..eval_runs-1
of seed 900001 (the evaluation runs of docs/dqn.md) before and after training: the mean
completion time in steps. With PettingZoo importable (../shared/pydeps) the environment is
wrapped in its OrderEnforcingWrapper and AssertOutOfBoundsWrapper, and it is PettingZoo's
AECEnv; without, the same loop runs on seqalloc.env alone.
"""
import sys
import time

import numpy as np

from seqalloc.env import PipelineEnv

try:
    from pettingzoo.utils.wrappers import AssertOutOfBoundsWrapper, OrderEnforcingWrapper
except ImportError:
    AssertOutOfBoundsWrapper = OrderEnforcingWrapper = None

GAMMA, LR, SCALE, RATE, EPS0, EPS1 = 0.75, 0.05, 0.1, 0.5, 0.2, 0.02


def wrap(env):
    return OrderEnforcingWrapper(AssertOutOfBoundsWrapper(env)) if OrderEnforcingWrapper else env


def choices(mask):
    """The allowed actions, without hold (action 0) when anything else is allowed."""
    allowed = np.flatnonzero(mask)
    return allowed[1:] if len(allowed) > 1 and allowed[0] == 0 else allowed


class LinearQ:
    """Q(s, a) = W[a] . [s, 1] for one robot."""

    def __init__(self, n_in, n_actions):
        self.w = np.zeros((n_actions, n_in + 1))

    @staticmethod
    def features(obs):
        return np.append(obs["observation"].astype(np.float64), 1.0)

    def best(self, phi, mask, rng):
        """The allowed action of highest value (ties at random: untrained, a random policy),
        holding only when nothing else is allowed: a greedy learner that holds in a state
        that holding does not change holds until the time cap."""
        q = self.w @ phi
        allowed = choices(mask)
        top = q[allowed].max()
        ties = allowed[q[allowed] == top]
        return int(ties[0] if len(ties) == 1 else rng.choice(ties)), float(top)

    def update(self, phi, action, target):
        error = target - self.w[action] @ phi
        self.w[action] += LR / (phi @ phi) * error * phi


def episode(env, learners, rng, eps, learn):
    """One episode through the AEC API; returns the completion time."""
    pending = {}  # agent -> (features, action, time) of its previous decision
    for agent in env.agent_iter():
        obs, reward, terminated, truncated, info = env.last()
        learner = learners[agent]
        if terminated or truncated:
            if learn and agent in pending:
                phi, a, then = pending.pop(agent)
                r = SCALE * (reward - RATE * (info["completion_time"] - then))
                learner.update(phi, a, r if terminated else r + GAMMA * float(learner.w[a] @ phi))
            env.step(None)
            continue
        phi, mask, now = learner.features(obs), obs["action_mask"], info["observation"].now
        action, value = learner.best(phi, mask, rng)
        if learn and agent in pending:
            prev_phi, prev_a, then = pending[agent]
            learner.update(prev_phi, prev_a, SCALE * (reward - RATE * (now - then)) + GAMMA * value)
        if eps and rng.random() < eps:
            action = int(rng.choice(choices(mask)))
        pending[agent] = (phi, action, now)
        env.step(action)
    return env.unwrapped.result()["completion_time"]


def evaluate(env, learners, runs):
    rng, times = np.random.default_rng(2), []
    for run in range(runs):
        env.reset(seed=900001, options={"run": run})
        times.append(episode(env, learners, rng, 0.0, False))
    return float(np.mean(times))


def train(scenario, episodes, eval_runs):
    """Trains one learner per robot for `episodes` episodes; returns the learners, the mean
    evaluation completion before and after, and the training time in seconds."""
    train_env, test_env = wrap(PipelineEnv(scenario)), wrap(PipelineEnv(scenario))
    agents = train_env.possible_agents
    n_in = train_env.observation_space(agents[0])["observation"].shape[0]
    learners = {a: LinearQ(n_in, train_env.action_space(a).n) for a in agents}
    rng = np.random.default_rng(1)
    before = evaluate(test_env, learners, eval_runs)
    start = time.perf_counter()
    train_env.reset(seed=12345)
    for e in range(episodes):
        if e:
            train_env.reset()
        eps = EPS0 + (EPS1 - EPS0) * e / max(episodes - 1, 1)
        episode(train_env, learners, rng, eps, True)
    elapsed = time.perf_counter() - start
    return learners, before, evaluate(test_env, learners, eval_runs), elapsed


def main():
    scenario = sys.argv[1] if len(sys.argv) > 1 else "scenarios/case1.ini"
    episodes = int(sys.argv[2]) if len(sys.argv) > 2 else 200
    eval_runs = int(sys.argv[3]) if len(sys.argv) > 3 else 20
    learners, before, after, elapsed = train(scenario, episodes, eval_runs)
    api = "PettingZoo's AECEnv, wrapped" if OrderEnforcingWrapper else "seqalloc.env alone"
    print(f"{scenario}: {len(learners)} independent linear Q learners ({api})")
    print(f"mean completion on runs 0-{eval_runs - 1} of seed 900001: {before:.1f} before, "
          f"{after:.1f} after {episodes} episodes ({elapsed:.1f} s of training)")


if __name__ == "__main__":
    main()
