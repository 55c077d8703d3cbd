-- Scaling with the robot count (Figs. 12-13): per configuration (scenario hash, robots, policy
-- and options) the three bounds, T_greedy - T_dqn of the bounds and the mean completion time.
-- Read down one scenario, comm and policy for its curve over the robot count.
--   sqlite3 -header -column results/seqalloc.db < results/queries/scaling_with_robots.sql
SELECT c.scenario, c.comm, c.policy_label AS policy, c.robots, COUNT(*) AS n,
       ROUND(AVG(bi.value), 1) AS ideal_bound,
       ROUND(AVG(bg.value), 1) AS greedy_bound,
       ROUND(AVG(bd.value), 1) AS dqn_bound,
       ROUND(AVG(bg.value) - AVG(bd.value), 1) AS greedy_minus_dqn,
       ROUND(AVG(r.completion_time), 1) AS mean
FROM run r JOIN run_config c ON c.run_id = r.run_id
JOIN lower_bound bi ON bi.run_id = r.run_id AND bi.name = 'ideal'
JOIN lower_bound bg ON bg.run_id = r.run_id AND bg.name = 'greedy'
JOIN lower_bound bd ON bd.run_id = r.run_id AND bd.name = 'dqn'
WHERE r.status = 'ok'
GROUP BY c.scenario, c.scenario_hash, c.robots, c.policy, c.policy_config
ORDER BY c.scenario, c.comm,
         CASE c.policy WHEN 'greedy' THEN 0 WHEN 'dqn' THEN 1 WHEN 'rollout' THEN 2 ELSE 3 END, c.policy_config,
         c.robots, c.scenario_hash;
