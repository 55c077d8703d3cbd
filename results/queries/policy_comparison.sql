-- Policy comparison: mean ± sd of the completion time per configuration (scenario and its
-- hash, robot count, policy and its options), with the greedy bound (eq. 3) and the DQN bound
-- (eq. 13) beside it (Figs. 9-11). `comm` and `policy` (with its options) label the variants;
-- `scenario_hash` tells apart scenarios of one name and comm label (e.g. two loss rates).
--   sqlite3 -header -column results/seqalloc.db < results/queries/policy_comparison.sql
-- Only one campaign: add  JOIN campaign_run l ON l.run_id = r.run_id AND l.campaign_name = 'paper'
SELECT c.scenario, substr(c.scenario_hash, 1, 8) AS scenario_hash, c.comm, c.robots,
       c.policy_label AS policy, COUNT(*) AS n,
       ROUND(AVG(r.completion_time), 1) AS mean,
       ROUND(sqrt(MAX(0, (SUM(r.completion_time * r.completion_time) - SUM(r.completion_time) * SUM(r.completion_time) / COUNT(*))
                         / MAX(1, COUNT(*) - 1))), 1) AS sd,
       ROUND(AVG(g.value), 1) AS greedy_bound,
       ROUND(AVG(d.value), 1) AS dqn_bound
FROM run r
JOIN run_config c ON c.run_id = r.run_id
JOIN lower_bound g ON g.run_id = r.run_id AND g.name = 'greedy'
JOIN lower_bound d ON d.run_id = r.run_id AND d.name = 'dqn'
WHERE r.status = 'ok'
GROUP BY c.scenario, c.scenario_hash, c.robots, c.policy, c.policy_config
ORDER BY c.scenario, c.robots, c.comm, c.scenario_hash,
         CASE c.policy WHEN 'greedy' THEN 0 WHEN 'dqn' THEN 1 WHEN 'rollout' THEN 2 ELSE 3 END, c.policy_config;
