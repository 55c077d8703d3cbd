"""Algorithm 1 of the paper (the greedy baseline) written in Python, as a seqalloc policy.

As a plugin policy (campaigns, SQLite, reports like any C++ policy):
    seqalloc run --policy python --policy-opt path=examples/python \
        --policy-opt module=greedy --policy-opt class=Greedy
Through the environment: env.step(Greedy().act(info["observation"])).
It gives the greedy plugin's runs exactly (same trace hashes; python/tests/test_policies.py).
"""
import seqalloc


class Greedy:
    """A free robot takes the first free task within reach, from its own segment up to k ahead;
    with none, it moves forward k segments (fewer at the end of the line). Connectivity is the
    engine's business: a hop that would break the chain is paused ("stop and wait")."""

    def __init__(self, args=""):
        self.args = args

    def rank(self, obs):
        p = obs.position
        for s in obs.free_tasks_within_reach():
            return [(s - p, True)]
        if p < obs.segments:
            return [(obs.last_in_reach - p, False)]
        return []

    def act(self, obs):
        """The action index the engine would apply (a hold when rank proposes none)."""
        ranked = self.rank(obs)
        return seqalloc.action_index(*ranked[0]) if ranked else 0
