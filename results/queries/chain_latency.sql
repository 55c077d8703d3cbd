-- Chain-protocol round latency against the robot count (linear in n_r: the delay §V-B.2 warns of).
-- One row per configuration (scenario hash, robots, policy, options).
-- Run: sqlite3 -markdown results/chain.db < results/queries/chain_latency.sql
SELECT c.scenario, c.comm, c.policy_label AS policy, c.robots,
       count(*) AS n,
       round(avg((SELECT value FROM scalar s WHERE s.run_id = r.run_id AND s.name = 'round_latency_mean')), 3) AS latency_mean,
       round(avg((SELECT value FROM scalar s WHERE s.run_id = r.run_id AND s.name = 'round_latency_p95')), 3)  AS latency_p95,
       round(avg((SELECT value FROM scalar s WHERE s.run_id = r.run_id AND s.name = 'messages_sent')
                 / (SELECT value FROM scalar s WHERE s.run_id = r.run_id AND s.name = 'comm_rounds')), 1)     AS messages_per_round,
       round(avg(r.completion_time), 1) AS completion
FROM run r JOIN run_config c ON c.run_id = r.run_id
WHERE r.status = 'ok'
GROUP BY c.scenario, c.scenario_hash, c.robots, c.policy, c.policy_config
ORDER BY c.scenario, c.comm, c.policy, c.policy_config, c.robots, c.scenario_hash;
