-- Robot failures (issue 16): one row per configuration (scenario hash, robots, policy and
-- options) with failures on (mtbf > 0 or a scripted `failures` list), with its failure keys:
-- how many runs failed (a task lost, or every robot failed for good); the completion time over
-- its ok runs; the paired difference to the no-failure run on the same pipeline (same run
-- number, policy and options, robots and every other run_param row: all but mtbf, failures,
-- repair and failure_work; both runs ok; the first stored one when there are several);
-- failures, tasks lost, work lost and splits per run over every run; the mean duration of a
-- split and the longest; the failure lower bound. `seqalloc report` ("Robot failures") gives
-- the same numbers. Runs stored before schema version 5 count as runs without failures.
-- Reads run_data's failure columns: a database of schema version 5 (seqalloc migrates a file
-- when it writes to it). Run: sqlite3 -markdown results/failures.db < results/queries/failure_table.sql
WITH fk AS MATERIALIZED (
    SELECT r.run_id,
           COALESCE((SELECT value FROM run_param p WHERE p.run_id = r.run_id AND p.name = 'mtbf'), 0)              AS mtbf,
           COALESCE((SELECT value FROM run_param p WHERE p.run_id = r.run_id AND p.name = 'failures'), 'none')     AS failures,
           COALESCE((SELECT value FROM run_param p WHERE p.run_id = r.run_id AND p.name = 'repair'), 0)            AS repair,
           COALESCE((SELECT value FROM run_param p WHERE p.run_id = r.run_id AND p.name = 'failure_work'), 'lost') AS work,
           (SELECT group_concat(x.name || '=' || typeof(x.value) || ':' || x.value, ';')
              FROM (SELECT p.name, p.value FROM run_param p WHERE p.run_id = r.run_id
                       AND p.name NOT IN ('mtbf', 'failures', 'repair', 'failure_work')
                     ORDER BY p.name) x)                                                                          AS pipeline
    FROM run r),
base AS MATERIALIZED (  -- the first stored no-failure run of each pipeline
    SELECT MIN(r.run_id) AS run_id, f.pipeline, r.policy, r.policy_config, r.robots, r.run_number
    FROM run r JOIN fk f ON f.run_id = r.run_id
    WHERE f.mtbf = 0 AND f.failures = 'none'
    GROUP BY f.pipeline, r.policy, r.policy_config, r.robots, r.run_number),
fr AS (  -- every failure run; x = its completion time when ok, d = x less its pair's (both ok)
    SELECT r.run_id, r.status, f.mtbf, f.failures, f.repair, f.work,
           CASE WHEN r.status = 'ok' THEN r.completion_time END                      AS x,
           CASE WHEN r.status = 'ok' THEN r.completion_time - b.completion_time END  AS d,
           d.robot_failures  AS n_fail,
           d.tasks_lost      AS n_lost,
           d.work_lost_steps AS work_lost,
           d.splits          AS n_split,
           d.split_steps     AS split_steps,
           d.split_max_steps AS split_max,
           (SELECT value FROM lower_bound_extra l WHERE l.run_id = r.run_id AND l.name = 'failure') AS bound
    FROM run r JOIN fk f ON f.run_id = r.run_id
    LEFT JOIN base p ON p.pipeline = f.pipeline AND p.policy = r.policy
         AND p.policy_config = r.policy_config AND p.robots = r.robots AND p.run_number = r.run_number
    LEFT JOIN run b ON b.run_id = p.run_id AND b.status = 'ok'
    JOIN run_data d ON d.run_id = r.run_id  -- the failure columns (schema 5), not the scalar view
    WHERE f.mtbf > 0 OR f.failures != 'none')
SELECT c.scenario,
       c.robots,
       c.policy_label                                           AS policy,
       fr.mtbf, fr.repair, fr.failures, fr.work,
       count(*)                                                 AS n,
       sum(fr.status = 'failed')                                AS failed,
       round(100.0 * sum(fr.status = 'failed') / count(*), 1)   AS failed_pct,
       count(fr.x)                                              AS ok,
       round(avg(fr.x), 1)                                      AS mean,
       round(sqrt(MAX(0, (sum(fr.x * fr.x) - sum(fr.x) * sum(fr.x) / count(fr.x)) / MAX(1, count(fr.x) - 1))), 1) AS sd,
       count(fr.d)                                              AS pairs,
       round(avg(fr.d), 1)                                      AS diff,
       round(sqrt(MAX(0, (sum(fr.d * fr.d) - sum(fr.d) * sum(fr.d) / count(fr.d)) / MAX(1, count(fr.d) - 1))), 1) AS diff_sd,
       round(avg(fr.n_fail), 2)                                 AS failures_run,
       round(avg(fr.n_lost), 2)                                 AS lost_run,
       round(avg(fr.work_lost), 1)                              AS work_lost_run,
       round(avg(fr.n_split), 2)                                AS splits_run,
       round(sum(fr.split_steps) / NULLIF(sum(fr.n_split), 0), 1) AS split_mean,
       round(max(fr.split_max), 1)                              AS split_max,
       round(avg(fr.bound), 1)                                  AS bound
FROM fr JOIN run_config c ON c.run_id = fr.run_id
GROUP BY c.scenario, c.scenario_hash, c.robots, c.policy, c.policy_config
ORDER BY c.scenario, c.robots,
         CASE c.policy WHEN 'greedy' THEN 0 WHEN 'dqn' THEN 1 WHEN 'rollout' THEN 2 ELSE 3 END,
         c.policy_config, fr.failures, fr.work, fr.repair, fr.mtbf, c.scenario_hash;
