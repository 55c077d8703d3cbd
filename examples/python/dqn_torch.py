"""A Double DQN trained through seqalloc.env.PipelineEnv with PyTorch (optional: python3-torch).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/dqn_torch.py [scenario.ini] [updates]

The built-in trainer's network and update, in Python (plugins/dqn, preset iterated without its
selection runs): the Fig. 7 state, an MLP 3k+4 -> 128 -> 64 -> 32 -> 32 -> 2(k+1) with LeakyReLU
(0.01), SMDP transitions from one decision of a robot to its next with reward r = x + eta scaled
by 0.1 and gamma = 0.75 per decision, epsilon-greedy collection (0.1) over the allowed actions
(the mask also bounds the target's max; the first 20 episodes follow Algorithm 1, as the
built-in trainer's first round does, then the network), Double-DQN targets with the target network copied
every 10 updates, Adam 1e-3, Huber loss, batch 64. The
greedy network is then evaluated on runs 0-99 of seed 900001, the evaluation runs of docs/dqn.md,
beside Algorithm 1 on the same runs.
"""
import sys
import time

import numpy as np

try:
    import torch
    import torch.nn as nn
except ImportError:
    sys.exit("dqn_torch.py needs PyTorch: apt-get install python3-torch")

import seqalloc
from seqalloc.env import PipelineEnv

scenario = sys.argv[1] if len(sys.argv) > 1 else "scenarios/case1.ini"
updates = int(sys.argv[2]) if len(sys.argv) > 2 else 20000
GAMMA, BATCH, EPS, SYNC, SCALE = 0.75, 64, 0.1, 10, 0.1
torch.manual_seed(1)
torch.set_num_threads(1)
rng = np.random.default_rng(1)
train_env = PipelineEnv(scenario, seed=12345)  # training pipelines: another seed than evaluation
n_in, n_out = train_env.observation_space(None)["observation"].shape[0], train_env.action_space(None).n


def mlp():
    sizes, layers = [n_in, 128, 64, 32, 32], []
    for a, b in zip(sizes, sizes[1:]):
        layers += [nn.Linear(a, b), nn.LeakyReLU(0.01)]
    return nn.Sequential(*layers, nn.Linear(sizes[-1], n_out))


q, target = mlp(), mlp()
target.load_state_dict(q.state_dict())
opt = torch.optim.Adam(q.parameters(), lr=1e-3)
buffer = []  # (state, action, reward, next_state, next_mask, done)


def choose(obs, eps):
    allowed = np.flatnonzero(obs["action_mask"])
    if rng.random() < eps:
        return int(rng.choice(allowed))
    with torch.no_grad():
        values = q(torch.from_numpy(obs["observation"])).numpy()
    values[obs["action_mask"] == 0] = -np.inf
    return int(values.argmax())


def collect_episode(behaviour):
    """One episode of `behaviour` (the greedy baseline first, as the built-in trainer's first
    round, then the network), epsilon-greedy over the allowed actions."""
    train_env.reset()
    pending = {}  # agent -> (state, action): its open transition
    for agent in train_env.agent_iter():
        obs, reward, term, trunc, info = train_env.last()
        if agent in pending:
            s, a = pending.pop(agent)
            buffer.append((s, a, SCALE * reward, obs["observation"], obs["action_mask"], term or trunc))
        if term or trunc:
            train_env.step(None)
            continue
        if behaviour == "greedy":
            a = (int(rng.choice(np.flatnonzero(obs["action_mask"]))) if rng.random() < EPS
                 else baseline.act(info["observation"]))
        else:
            a = choose(obs, EPS)
        pending[agent] = (obs["observation"], a)
        train_env.step(a)


def update():
    idx = rng.integers(len(buffer), size=BATCH)
    s, a, r, s2, m2, d = zip(*(buffer[i] for i in idx))
    s, s2 = torch.from_numpy(np.stack(s)), torch.from_numpy(np.stack(s2))
    a = torch.tensor(a)
    r, d = torch.tensor(r, dtype=torch.float32), torch.tensor(d, dtype=torch.float32)
    m2 = torch.from_numpy(np.stack(m2)).bool()
    with torch.no_grad():  # Double DQN: the online network picks, the target network values
        best = q(s2).masked_fill(~m2, -1e9).argmax(1, keepdim=True)
        y = r + GAMMA * (1 - d) * target(s2).gather(1, best).squeeze(1)
    loss = nn.functional.smooth_l1_loss(q(s).gather(1, a.unsqueeze(1)).squeeze(1), y)
    opt.zero_grad()
    loss.backward()
    opt.step()


sys.path.insert(0, "examples/python")
from greedy import Greedy  # noqa: E402

baseline = Greedy()
start = time.perf_counter()
done = 0
for _ in range(20):  # ~10,000 tuples of the baseline, as the built-in trainer's first round
    collect_episode("greedy")
while done < updates:
    collect_episode("network")
    for _ in range(min(500, updates - done)):
        update()
        done += 1
        if done % SYNC == 0:
            target.load_state_dict(q.state_dict())
    buffer = buffer[-100000:]
print(f"trained {updates} updates in {time.perf_counter() - start:.0f} s")

greedy = Greedy()
results = {"dqn (torch)": [], "greedy": []}
for name in results:
    env = PipelineEnv(scenario, seed=900001)
    for run in range(100):
        env.reset(options={"run": run})
        for agent in env.agent_iter():
            obs, _, term, trunc, info = env.last()
            if term or trunc:
                env.step(None)
            elif name == "greedy":
                env.step(greedy.act(info["observation"]))
            else:
                env.step(choose(obs, 0.0))
        results[name].append(env.result()["completion_time"])
for name, times in results.items():
    print(f"{name:12s} mean completion {np.mean(times):.1f} +- {np.std(times, ddof=1) / 10:.1f} (runs 0-99, seed 900001)")
