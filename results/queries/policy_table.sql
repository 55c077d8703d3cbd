-- Greedy, DQN, DQN + rollout, greedy + rollout per scenario and robot count, with the gap to
-- the three lower bounds (eqs. 2, 3, 13). One row per configuration (scenario hash, robots,
-- policy and options); the label names the base and the preset (from the model file's name,
-- as scripts/policy_table.sh names them: case1_iterated.dqn), and gains the options in
-- brackets where two configurations of one scenario would read alike; a scenario name that
-- stands for two scenarios (say ideal and chain) gains the first digits of its hash.
-- Run: sqlite3 -markdown results/policies/policies.db < results/queries/policy_table.sql
WITH labelled AS (
    SELECT r.*,
           CASE
             WHEN r.policy = 'rollout' AND r.policy_config LIKE '%base=dqn%' THEN
                  'dqn ' || CASE WHEN r.policy_config LIKE '%iterated%' THEN 'iterated' ELSE 'paper' END || ' + rollout'
             WHEN r.policy = 'rollout' THEN 'greedy + rollout'
             WHEN r.policy = 'dqn' THEN 'dqn ' || CASE WHEN r.policy_config LIKE '%iterated%' THEN 'iterated' ELSE 'paper' END
             ELSE r.policy
           END || CASE WHEN r.policy_config LIKE '%horizon=32%' THEN ' (m=32, s=4)' ELSE '' END AS label
    FROM run r WHERE r.status = 'ok'
),
alike AS (
    SELECT scenario_hash, robots, label FROM labelled
    GROUP BY scenario_hash, robots, label HAVING count(DISTINCT policy || ';' || policy_config) > 1
),
renamed AS (
    SELECT scenario, robots FROM labelled GROUP BY scenario, robots
    HAVING count(DISTINCT scenario_hash) > 1
)
SELECT scenario || CASE WHEN EXISTS (SELECT 1 FROM renamed n WHERE n.scenario = l.scenario
                                     AND n.robots = l.robots)
                        THEN ' (' || substr(scenario_hash, 1, 8) || ')' ELSE '' END AS scenario,
       robots,
       label || CASE WHEN EXISTS (SELECT 1 FROM alike a WHERE a.scenario_hash = l.scenario_hash
                                  AND a.robots = l.robots AND a.label = l.label)
                     THEN ' [' || policy_config || ']' ELSE '' END AS policy,
       count(*) AS n,
       round(avg(completion_time), 1) AS mean,
       round(sqrt((sum(completion_time * completion_time) - sum(completion_time) * sum(completion_time) / count(*)) / (count(*) - 1)), 1) AS sd,
       round(avg(completion_time) - avg((SELECT value FROM lower_bound b WHERE b.run_id = l.run_id AND b.name = 'ideal')), 1) AS gap_ideal,
       round(avg(completion_time) - avg((SELECT value FROM lower_bound b WHERE b.run_id = l.run_id AND b.name = 'greedy')), 1) AS gap_greedy_lb,
       round(avg(completion_time) - avg((SELECT value FROM lower_bound b WHERE b.run_id = l.run_id AND b.name = 'dqn')), 1) AS gap_dqn_lb,
       round(avg(wait_steps), 1) AS wait
FROM labelled l
GROUP BY l.scenario_hash, l.scenario, l.robots, l.policy, l.policy_config
ORDER BY l.robots, l.scenario, min(l.run_id);
