-- The summary views of every schema version; they read only run, run_param and lower_bound
-- (tables in versions 1 and 2, views in version 3), so `seqalloc report` builds them over an
-- in-memory copy of any file's runs too.
CREATE VIEW IF NOT EXISTS run_vs_bound AS
    SELECT r.run_id, r.campaign_id, r.scenario, r.scenario_hash, r.policy, r.policy_config, r.robots, r.seed, r.run_number,
           r.completion_time, b.name AS bound, b.value AS bound_value,
           r.completion_time / b.value AS ratio, r.completion_time - b.value AS gap
    FROM run r JOIN lower_bound b ON b.run_id = r.run_id
    WHERE r.status = 'ok';
CREATE VIEW IF NOT EXISTS summary AS
    SELECT scenario, scenario_hash, policy, policy_config, robots,
           COUNT(*) AS n,
           AVG(completion_time) AS mean,
           CASE WHEN COUNT(*) > 1 THEN
               sqrt(MAX(0, (SUM(completion_time * completion_time) - SUM(completion_time) * SUM(completion_time) / COUNT(*)) / (COUNT(*) - 1)))
           ELSE 0 END AS sd,
           MIN(completion_time) AS min,
           MAX(completion_time) AS max,
           AVG(wait_steps) AS mean_wait_steps
    FROM run WHERE status = 'ok'
    GROUP BY scenario_hash, scenario, policy, policy_config, robots;
-- The mean of each lower bound per configuration of `summary` (one row per bound name).
CREATE VIEW IF NOT EXISTS summary_bounds AS
    SELECT r.scenario, r.scenario_hash, r.policy, r.policy_config, r.robots, b.name AS bound, AVG(b.value) AS value
    FROM run r JOIN lower_bound b ON b.run_id = r.run_id
    WHERE r.status = 'ok'
    GROUP BY r.scenario_hash, r.scenario, r.policy, r.policy_config, r.robots, b.name;
-- What tells one run's configuration from another's, readably: `comm` is the communication
-- mode with its loss model ('ideal', 'chain', 'chain+gilbert'); `policy_label` the policy with
-- its options ('rollout [base=dqn;model=m.bin]'). Two configurations may still share both
-- labels (another loss rate, say): group by scenario_hash and policy_config, never by labels.
CREATE VIEW IF NOT EXISTS run_config AS
    SELECT r.run_id, r.scenario, r.scenario_hash, r.robots, r.policy, r.policy_config,
           CASE WHEN COALESCE(c.value, 'ideal') = 'ideal' THEN 'ideal'
                WHEN COALESCE(l.value, 'none') = 'none' THEN c.value
                ELSE c.value || '+' || l.value END AS comm,
           r.policy || CASE WHEN r.policy_config = '' THEN '' ELSE ' [' || r.policy_config || ']' END
               AS policy_label
    FROM run r
    LEFT JOIN run_param c ON c.run_id = r.run_id AND c.name = 'comm'
    LEFT JOIN run_param l ON l.run_id = r.run_id AND l.name = 'loss_model';
