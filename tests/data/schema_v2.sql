-- The result schema of version 2, verbatim (results/schema.sql before version 3): tests/test_store.cpp
-- builds databases of the older version from it, to check their migration, merge and report.
-- seqalloc result schema, version 2 (PRAGMA user_version). Documented in docs/results.md.
-- A version-1 file is migrated when opened for writing (results/result_store.cpp).
CREATE TABLE IF NOT EXISTS campaign (
    campaign_id   INTEGER PRIMARY KEY,
    name          TEXT NOT NULL,
    kind          TEXT NOT NULL,        -- run | campaign | train
    created_at    TEXT NOT NULL,        -- ISO-8601, UTC
    git_commit    TEXT NOT NULL,
    git_dirty     INTEGER NOT NULL,
    compiler      TEXT NOT NULL,
    build_type    TEXT NOT NULL,
    seqalloc_version TEXT NOT NULL,
    command_line  TEXT NOT NULL,
    source_text   TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS run (
    run_id          INTEGER PRIMARY KEY,
    campaign_id     INTEGER NOT NULL REFERENCES campaign(campaign_id),
    run_number      INTEGER NOT NULL,
    seed            INTEGER NOT NULL,
    scenario        TEXT NOT NULL,
    scenario_hash   TEXT NOT NULL,
    robots          INTEGER NOT NULL,
    policy          TEXT NOT NULL,
    policy_version  TEXT NOT NULL,
    policy_sha256   TEXT NOT NULL,
    policy_config   TEXT NOT NULL,
    status          TEXT NOT NULL,       -- ok | timeout | stalled
    completion_time REAL NOT NULL,       -- time steps
    wait_steps      REAL NOT NULL,       -- robot-steps paused by connectivity (measured xi)
    events          INTEGER NOT NULL,
    decisions       INTEGER NOT NULL,
    invalid_actions INTEGER NOT NULL,
    trace_hash      TEXT NOT NULL,       -- 16 hex digits
    wall_time       REAL NOT NULL,       -- seconds of simulation for this run
    -- The plugin file that ran (absolute); last because version 1 lacked it ('' in its runs).
    policy_path     TEXT NOT NULL DEFAULT ''
);
CREATE INDEX IF NOT EXISTS run_by_campaign ON run(campaign_id);
CREATE INDEX IF NOT EXISTS run_by_key ON run(scenario_hash, policy, robots, seed, run_number);
CREATE TABLE IF NOT EXISTS run_param (
    run_id INTEGER NOT NULL REFERENCES run(run_id),
    name   TEXT NOT NULL,
    -- No declared type, so no affinity: integer and real keys are stored as numbers and
    -- compare as numbers, text keys (name, comm, ...) stay text.
    value  NOT NULL,
    PRIMARY KEY (run_id, name)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS lower_bound (
    run_id INTEGER NOT NULL REFERENCES run(run_id),
    name   TEXT NOT NULL,                -- ideal | greedy | dqn
    value  REAL NOT NULL,
    PRIMARY KEY (run_id, name)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS scalar (
    run_id INTEGER NOT NULL REFERENCES run(run_id),
    name   TEXT NOT NULL,
    value  REAL NOT NULL,
    PRIMARY KEY (run_id, name)
) WITHOUT ROWID;
-- Campaign bookkeeping: which stored run answers which run of a campaign. The
-- primary key makes storing a run twice impossible; resuming fills in the missing keys.
CREATE TABLE IF NOT EXISTS campaign_run (
    campaign_name TEXT NOT NULL,          -- the campaign file's name key
    run_key       TEXT NOT NULL,          -- SHA-256 of the run identity (core/campaign/campaign.hpp)
    run_id        INTEGER NOT NULL UNIQUE REFERENCES run(run_id),
    run_index     INTEGER NOT NULL,       -- position in the campaign's expansion
    experiment    TEXT NOT NULL,          -- the section that asked for the run
    PRIMARY KEY (campaign_name, run_key)
) WITHOUT ROWID;
CREATE INDEX IF NOT EXISTS campaign_run_by_index ON campaign_run(campaign_name, run_index);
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
