-- Distance to the optimum: one row per configuration (scenario hash, robots, policy and
-- options) whose ok runs have an ok `optimum` run (`seqalloc optimum`) on the same pipeline:
-- same scenario hash, seed and run number, so the same loads. When a pipeline has several
-- optimum runs, a proven one (scalar `proven` = 1) is taken first, then the shortest, then the
-- first stored. `seqalloc report` ("Distance to the optimum", second table) gives the same
-- numbers; tests/test_report.cpp checks both on one database.
--   n              pairs (ok run, optimum run)
--   proven         of which the optimum is proven
--   optimum, mean  mean optimum and mean completion time of the run, over every pair
--   gap, gap_pct   mean completion − optimum (time steps) and its mean share of the optimum
--                  (%), over the proven pairs only (NULL without any)
--   optimal_pct    proven pairs whose run reached the optimum (%)
--   instance       mean `instance` lower bound of the runs, over the pairs with one
--   optimum_minus_instance   mean optimum − instance bound over those pairs: how tight it is
-- The `optimum` policy's own rows (gap 0) are there for reference.
-- Reads the tables (run_data, setup, param_set_row, lower_bound_extra, scalar_extra), not the
-- views `run`, `lower_bound` and `scalar`: a lookup through the UNION ALL views cannot use
-- the (run_id, name) keys and is slow on a large file. Schema version 3 or later.
-- Run: sqlite3 -markdown results/optimum.db < results/queries/optimum_table.sql
WITH ok AS MATERIALIZED (  -- every ok run with its pipeline, n_s, instance bound and proof
    SELECT r.run_id, s.scenario, s.scenario_hash, s.seed, s.robots, s.policy, s.policy_config,
           r.run_number, r.completion_time AS x,
           seg.value                AS segments,
           li.value                 AS instance,
           COALESCE(pr.value, 0) = 1 AS proven
    FROM run_data r JOIN setup s ON s.setup_id = r.setup_id
    LEFT JOIN param_set_row seg ON seg.param_set_id = s.param_set_id AND seg.name = 'segments'
    LEFT JOIN lower_bound_extra li ON li.run_id = r.run_id AND li.name = 'instance'
    LEFT JOIN scalar_extra pr ON pr.run_id = r.run_id AND pr.name = 'proven'
    WHERE r.status = 'ok'),
best AS MATERIALIZED (  -- the optimum run of each pipeline: proven first, then shortest
    SELECT scenario_hash, seed, run_number, x AS opt, proven
    FROM (SELECT o.*, row_number() OVER (PARTITION BY scenario_hash, seed, run_number
                                         ORDER BY proven DESC, x, run_id) AS k
          FROM ok o WHERE policy = 'optimum')
    WHERE k = 1),
pair AS (  -- every ok run with its pipeline's optimum
    SELECT ok.scenario, ok.scenario_hash, ok.robots, ok.policy, ok.policy_config, ok.segments,
           ok.x, ok.instance, b.opt, b.proven,
           CASE WHEN b.proven THEN ok.x - b.opt END                         AS gap,
           CASE WHEN b.proven THEN 100.0 * (ok.x - b.opt) / NULLIF(b.opt, 0) END AS gap_pct,
           CASE WHEN b.proven THEN ok.x <= b.opt + 1e-9 END                 AS optimal,
           b.opt - ok.instance                                              AS tight
    FROM ok JOIN best b ON b.scenario_hash = ok.scenario_hash AND b.seed = ok.seed
                       AND b.run_number = ok.run_number)
SELECT scenario,
       substr(scenario_hash, 1, 8)                                   AS hash,
       robots,
       max(segments)                                                 AS n_s,
       policy || CASE WHEN policy_config = '' THEN '' ELSE ' [' || policy_config || ']' END
                                                                     AS policy,
       count(*)                                                      AS n,
       sum(proven)                                                   AS proven,
       round(avg(opt), 1)                                            AS optimum,
       round(avg(x), 1)                                              AS mean,
       round(avg(gap), 1)                                            AS gap,
       round(avg(gap_pct), 2)                                        AS gap_pct,
       round(100.0 * avg(optimal), 1)                                AS optimal_pct,
       round(avg(instance), 1)                                       AS instance,
       round(avg(tight), 1)                                          AS optimum_minus_instance
FROM pair
GROUP BY scenario, scenario_hash, robots, pair.policy, policy_config
ORDER BY scenario, robots, n_s,
         CASE pair.policy WHEN 'greedy' THEN 0 WHEN 'dqn' THEN 1 WHEN 'rollout' THEN 2
                          WHEN 'optimum' THEN 4 ELSE 3 END,
         pair.policy, policy_config, scenario_hash;
