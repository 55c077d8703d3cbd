-- Gap to the lower bounds: how far each policy's mean completion time lies above each bound
-- (ideal eq. 2, greedy eq. 3, dqn eq. 13), absolute and as a ratio. Uses the run_vs_bound view.
--   sqlite3 -header -column results/seqalloc.db < results/queries/gap_to_bounds.sql
SELECT scenario, robots, policy, bound,
       COUNT(*) AS n,
       ROUND(AVG(bound_value), 1) AS bound_value,
       ROUND(AVG(gap), 1) AS mean_gap,
       ROUND(AVG(ratio), 3) AS mean_ratio,
       SUM(gap < 0) AS runs_below_bound
FROM run_vs_bound
GROUP BY scenario, scenario_hash, robots, policy, bound
ORDER BY scenario, robots, policy, bound;
