-- Gap to the lower bounds: how far each configuration's mean completion time lies above each
-- bound (ideal eq. 2, greedy eq. 3, dqn eq. 13), absolute and as a ratio. Uses the run_vs_bound
-- view; one row per configuration (scenario hash, robots, policy, options) and bound.
--   sqlite3 -header -column results/seqalloc.db < results/queries/gap_to_bounds.sql
SELECT c.scenario, substr(c.scenario_hash, 1, 8) AS scenario_hash, c.comm, c.robots,
       c.policy_label AS policy, v.bound,
       COUNT(*) AS n,
       ROUND(AVG(v.bound_value), 1) AS bound_value,
       ROUND(AVG(v.gap), 1) AS mean_gap,
       ROUND(AVG(v.ratio), 3) AS mean_ratio,
       SUM(v.gap < 0) AS runs_below_bound
FROM run_vs_bound v JOIN run_config c ON c.run_id = v.run_id
GROUP BY c.scenario, c.scenario_hash, c.robots, c.policy, c.policy_config, v.bound
ORDER BY c.scenario, c.robots, c.comm, c.scenario_hash, c.policy, c.policy_config, v.bound;
