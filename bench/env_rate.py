"""Agent steps/s of the AEC loop (last() + step(), the last allowed action: the furthest move,
taking its task) on PipelineEnv, bare and wrapped in PettingZoo's OrderEnforcingWrapper(AssertOutOfBoundsWrapper(env)): medians of 5
repetitions x 20 episodes of case 1, the two alternating in one process (docs/python.md).

    PYTHONPATH=build/python:../shared/pydeps /usr/bin/python3 bench/env_rate.py [scenario.ini]
"""
import statistics
import sys
import time

from pettingzoo.utils.wrappers import AssertOutOfBoundsWrapper, OrderEnforcingWrapper

from seqalloc.env import PipelineEnv


def rate(env, episodes=20):
    steps = 0
    start = time.perf_counter()
    for _ in range(episodes):
        env.reset()
        for agent in env.agent_iter():
            obs, _, term, trunc, _ = env.last()
            if term or trunc:
                env.step(None)
                continue
            env.step(int(obs["action_mask"].nonzero()[0][-1]))
            steps += 1
    return steps / (time.perf_counter() - start)


def main():
    scenario = sys.argv[1] if len(sys.argv) > 1 else "scenarios/case1.ini"
    loops = {"bare": lambda: PipelineEnv(scenario),
             "wrapped": lambda: OrderEnforcingWrapper(AssertOutOfBoundsWrapper(PipelineEnv(scenario)))}
    rates = {name: [] for name in loops}
    for _ in range(5):
        for name, make in loops.items():
            rates[name].append(rate(make()))
    for name, r in rates.items():
        print(f"{name:8s} {statistics.median(r):10,.0f} agent steps/s (median of 5 x 20 episodes)")


if __name__ == "__main__":
    main()
