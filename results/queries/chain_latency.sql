-- Chain-protocol round latency against the robot count (linear in n_r: the delay §V-B.2 warns of).
-- Run: sqlite3 -markdown results/chain.db < results/queries/chain_latency.sql
SELECT r.robots,
       count(*) AS n,
       round(avg((SELECT value FROM scalar s WHERE s.run_id = r.run_id AND s.name = 'round_latency_mean')), 3) AS latency_mean,
       round(avg((SELECT value FROM scalar s WHERE s.run_id = r.run_id AND s.name = 'round_latency_p95')), 3)  AS latency_p95,
       round(avg((SELECT value FROM scalar s WHERE s.run_id = r.run_id AND s.name = 'messages_sent')
                 / (SELECT value FROM scalar s WHERE s.run_id = r.run_id AND s.name = 'comm_rounds')), 1)     AS messages_per_round,
       round(avg(r.completion_time), 1) AS completion
FROM run r WHERE r.status = 'ok'
GROUP BY r.robots ORDER BY r.robots;
