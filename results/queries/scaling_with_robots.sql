-- Scaling with the robot count (Figs. 12-13): per scenario and robot count, the three bounds,
-- T_greedy - T_dqn of the bounds, and every policy's mean completion time as a column.
--   sqlite3 -header -column results/seqalloc.db < results/queries/scaling_with_robots.sql
SELECT r.scenario, r.robots,
       ROUND(AVG(CASE WHEN b.name = 'ideal' THEN b.value END), 1) AS ideal_bound,
       ROUND(AVG(CASE WHEN b.name = 'greedy' THEN b.value END), 1) AS greedy_bound,
       ROUND(AVG(CASE WHEN b.name = 'dqn' THEN b.value END), 1) AS dqn_bound,
       ROUND(AVG(CASE WHEN b.name = 'greedy' THEN b.value END) - AVG(CASE WHEN b.name = 'dqn' THEN b.value END), 1)
           AS greedy_minus_dqn,
       ROUND(AVG(CASE WHEN b.name = 'ideal' AND r.policy = 'greedy' THEN r.completion_time END), 1) AS greedy_mean,
       ROUND(AVG(CASE WHEN b.name = 'ideal' AND r.policy = 'dqn' THEN r.completion_time END), 1) AS dqn_mean,
       ROUND(AVG(CASE WHEN b.name = 'ideal' AND r.policy = 'rollout' THEN r.completion_time END), 1) AS rollout_mean
FROM run r JOIN lower_bound b ON b.run_id = r.run_id
WHERE r.status = 'ok'
GROUP BY r.scenario, r.scenario_hash, r.robots
ORDER BY r.scenario, r.robots;
