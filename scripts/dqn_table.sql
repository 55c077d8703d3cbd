-- The greedy vs DQN table of docs/dqn.md, from the database written by scripts/dqn_experiments.sh:
--   sqlite3 -markdown build-dqn/models/dqn_results.db < scripts/dqn_table.sql
WITH s AS (
  SELECT r.scenario, r.robots,
         CASE WHEN r.policy = 'greedy' THEN 'greedy'
              WHEN r.policy_config LIKE '%iterated%' THEN 'dqn iterated'
              ELSE 'dqn paper' END AS policy,
         count(*) AS runs, avg(r.completion_time) AS mean,
         sqrt(sum(r.completion_time * r.completion_time) / count(*) - avg(r.completion_time) * avg(r.completion_time))
           * sqrt(count(*) * 1.0 / (count(*) - 1)) AS sd,
         sum(r.status <> 'ok') AS not_ok,
         min(r.run_number) AS first_run, max(r.run_number) AS last_run,
         avg(bi.value) AS ideal, avg(bg.value) AS lb_greedy, avg(bd.value) AS lb_dqn
  FROM run r
  JOIN lower_bound bi ON bi.run_id = r.run_id AND bi.name = 'ideal'
  JOIN lower_bound bg ON bg.run_id = r.run_id AND bg.name = 'greedy'
  JOIN lower_bound bd ON bd.run_id = r.run_id AND bd.name = 'dqn'
  GROUP BY 1, 2, 3)
SELECT scenario, robots, policy, runs, first_run || '..' || last_run AS eval_runs, printf('%.1f', mean) AS mean, printf('%.1f', sd) AS sd, not_ok,
       printf('%.1f', mean - ideal) AS gap_ideal, printf('%.1f', mean - lb_greedy) AS gap_greedy_lb,
       printf('%.1f', mean - lb_dqn) AS gap_dqn_lb,
       printf('%.1f', mean - (SELECT g.mean FROM s g WHERE g.scenario = s.scenario AND g.robots = s.robots AND g.policy = 'greedy')) AS vs_greedy
FROM s ORDER BY robots, scenario, policy DESC;
