-- Completion time against link loss: one row per configuration (scenario hash, robots, policy
-- and options), with its loss rate and the protocol's own figures.
-- Run: sqlite3 -markdown results/loss.db < results/queries/loss_table.sql
SELECT c.scenario,
       c.policy_label                                 AS policy,
       c.comm,
       c.robots,
       p.value                                        AS loss_rate,
       count(*)                                       AS n,
       round(avg(r.completion_time), 1)               AS mean,
       round(sqrt(avg(r.completion_time * r.completion_time) - avg(r.completion_time) * avg(r.completion_time)), 1) AS sd_pop,
       round(avg(r.wait_steps), 1)                    AS conn_wait,
       round(avg((SELECT value FROM scalar s WHERE s.run_id = r.run_id AND s.name = 'protocol_wait_steps')), 1) AS proto_wait,
       round(avg((SELECT value FROM scalar s WHERE s.run_id = r.run_id AND s.name = 'messages_lost')), 1)       AS lost_msgs,
       round(avg((SELECT value FROM scalar s WHERE s.run_id = r.run_id AND s.name = 'stale_decisions')), 1)     AS stale,
       round(avg((SELECT value FROM scalar s WHERE s.run_id = r.run_id AND s.name = 'round_latency_mean')), 3)  AS latency,
       round(avg(r.invalid_actions), 1)               AS refused
FROM run r JOIN run_config c ON c.run_id = r.run_id
JOIN run_param p ON p.run_id = r.run_id AND p.name = 'loss_rate'
WHERE r.status = 'ok'
GROUP BY c.scenario, c.scenario_hash, c.robots, c.policy, c.policy_config
ORDER BY c.scenario, c.policy, c.policy_config, c.comm, c.robots, p.value, c.scenario_hash;
