-- Policy comparison: mean ± sd of the completion time per scenario, robot count and policy,
-- with the greedy bound (eq. 3) and the DQN bound (eq. 13) beside it (Figs. 9-11).
--   sqlite3 -header -column results/seqalloc.db < results/queries/policy_comparison.sql
-- Only one campaign: add  JOIN campaign_run l ON l.run_id = r.run_id AND l.campaign_name = 'paper'
SELECT r.scenario, r.robots, r.policy, COUNT(*) AS n,
       ROUND(AVG(r.completion_time), 1) AS mean,
       ROUND(sqrt(MAX(0, (SUM(r.completion_time * r.completion_time) - SUM(r.completion_time) * SUM(r.completion_time) / COUNT(*))
                         / MAX(1, COUNT(*) - 1))), 1) AS sd,
       ROUND(AVG(g.value), 1) AS greedy_bound,
       ROUND(AVG(d.value), 1) AS dqn_bound
FROM run r
JOIN lower_bound g ON g.run_id = r.run_id AND g.name = 'greedy'
JOIN lower_bound d ON d.run_id = r.run_id AND d.name = 'dqn'
WHERE r.status = 'ok'
GROUP BY r.scenario, r.scenario_hash, r.robots, r.policy
ORDER BY r.scenario, r.robots, CASE r.policy WHEN 'greedy' THEN 0 WHEN 'dqn' THEN 1 WHEN 'rollout' THEN 2 ELSE 3 END;
