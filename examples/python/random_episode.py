"""One episode of the pipeline environment with a random policy over the allowed actions.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/random_episode.py [scenario.ini] [seed]
"""
import sys
import time

import numpy as np

from seqalloc.env import PipelineEnv

scenario = sys.argv[1] if len(sys.argv) > 1 else "scenarios/case1.ini"
seed = int(sys.argv[2]) if len(sys.argv) > 2 else 1
env = PipelineEnv(scenario, seed=seed)
env.reset()
rng = np.random.default_rng(seed)
returns = {a: 0.0 for a in env.possible_agents}
steps = 0
start = time.perf_counter()
for agent in env.agent_iter():
    obs, reward, terminated, truncated, info = env.last()
    returns[agent] += reward
    if terminated or truncated:
        env.step(None)
        continue
    allowed = np.flatnonzero(obs["action_mask"])
    env.step(int(rng.choice(allowed)))
    steps += 1
elapsed = time.perf_counter() - start
result = env.result()
print(f"{scenario} run {env.run} of seed {seed}: {steps} decisions, completion {result['completion_time']:.0f} "
      f"steps ({result['status']}), trace {result['trace_hash']}")
print("return per robot:", {a: round(r) for a, r in returns.items()})
print(f"{steps / elapsed:,.0f} agent steps/s (random masked policy, numpy choice)")
