-- seqalloc result schema, version 5 (PRAGMA user_version). Documented in docs/results.md.
-- Versions 1 to 4 are migrated when opened for writing (results/result_store.cpp).
--
-- What every run of one configuration shares is stored once: its parameters (param_set, keyed
-- by the SHA-256 of its rows), its scenario, policy and lower bounds (setup). A run (run_data)
-- holds what is its own: run number, results, scalars. The views run, run_param, lower_bound and
-- scalar give the rows of the version-2 tables of those names, typed as they were.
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
-- One row per distinct set of run_param rows; hash = SHA-256 of its rows (result_store.cpp).
CREATE TABLE IF NOT EXISTS param_set (
    param_set_id INTEGER PRIMARY KEY,
    hash         TEXT NOT NULL UNIQUE
);
CREATE TABLE IF NOT EXISTS param_set_row (
    param_set_id INTEGER NOT NULL REFERENCES param_set(param_set_id),
    name         TEXT NOT NULL,
    -- No declared type, so no affinity: integer and real keys are stored as numbers and
    -- compare as numbers, text keys (name, comm, ...) stay text.
    value        NOT NULL,
    PRIMARY KEY (param_set_id, name)
) WITHOUT ROWID;
-- One row per configuration: the run columns every run of it shares, its parameter set and
-- its lower bounds (which depend on the scenario only; NULL when not stored).
CREATE TABLE IF NOT EXISTS setup (
    setup_id       INTEGER PRIMARY KEY,
    scenario_hash  TEXT NOT NULL,
    scenario       TEXT NOT NULL,
    seed           INTEGER NOT NULL,
    robots         INTEGER NOT NULL,
    policy         TEXT NOT NULL,
    policy_version TEXT NOT NULL,
    policy_sha256  TEXT NOT NULL,
    policy_config  TEXT NOT NULL,
    policy_path    TEXT NOT NULL,       -- the plugin file that ran (absolute; '' from version 1)
    param_set_id   INTEGER NOT NULL REFERENCES param_set(param_set_id),
    bound_ideal    REAL,
    bound_greedy   REAL,
    bound_dqn      REAL,
    UNIQUE (scenario_hash, scenario, seed, robots, policy, policy_version, policy_sha256,
            policy_config, policy_path, param_set_id, bound_ideal, bound_greedy, bound_dqn)
);
-- One row per Monte Carlo run. The scalars are columns (NULL when not stored: the
-- communication ones for comm = ideal, the robot-failure ones (version 5, appended last) for
-- runs without failures); scalar_extra holds any other name.
CREATE TABLE IF NOT EXISTS run_data (
    run_id          INTEGER PRIMARY KEY,
    campaign_id     INTEGER NOT NULL REFERENCES campaign(campaign_id),
    setup_id        INTEGER NOT NULL REFERENCES setup(setup_id),
    run_number      INTEGER NOT NULL,
    status          TEXT NOT NULL,       -- ok | timeout | stalled | failed
    completion_time REAL NOT NULL,       -- time steps
    wait_steps      REAL NOT NULL,       -- robot-steps paused by connectivity (measured xi)
    events          INTEGER NOT NULL,
    decisions       INTEGER NOT NULL,
    invalid_actions INTEGER NOT NULL,
    trace_hash      TEXT NOT NULL,       -- 16 hex digits
    wall_time       REAL NOT NULL,       -- seconds of simulation for this run
    hold_steps             REAL,
    rounds                 REAL,
    total_load             REAL,
    rejected_out_of_range  REAL,
    rejected_task_not_free REAL,
    rejected_abandons_task REAL,
    comm_rounds            REAL,
    messages_sent          REAL,
    messages_delivered     REAL,
    messages_lost          REAL,
    transmissions          REAL,
    collisions             REAL,
    bytes                  REAL,
    round_latency_mean     REAL,
    round_latency_p95      REAL,
    protocol_wait_steps    REAL,
    stale_decisions        REAL,
    estimated_actions      REAL,
    robot_failures         REAL,
    repairs                REAL,
    tasks_lost             REAL,
    tasks_released         REAL,
    work_lost_steps        REAL,
    splits                 REAL,
    split_steps            REAL,
    split_max_steps        REAL
);
CREATE INDEX IF NOT EXISTS run_by_campaign ON run_data(campaign_id);
CREATE INDEX IF NOT EXISTS run_by_setup ON run_data(setup_id, run_number);
CREATE TABLE IF NOT EXISTS scalar_extra (
    run_id INTEGER NOT NULL REFERENCES run_data(run_id),
    name   TEXT NOT NULL,
    value  REAL NOT NULL,
    PRIMARY KEY (run_id, name)
) WITHOUT ROWID;
-- Lower bounds other than ideal, greedy and dqn: `failure` (version 5, the expected-value bound
-- with robot failures, for runs with failures on when it is finite), any other name kept by
-- migrations and merges.
CREATE TABLE IF NOT EXISTS lower_bound_extra (
    run_id INTEGER NOT NULL REFERENCES run_data(run_id),
    name   TEXT NOT NULL,
    value  REAL NOT NULL,
    PRIMARY KEY (run_id, name)
) WITHOUT ROWID;
-- Campaign bookkeeping: which stored run answers which run of a campaign (version 4: the
-- campaign and experiment names as ids, the run key as its 32 bytes; the view campaign_run
-- gives version 3's rows). UNIQUE (name_id, run_key) makes storing a run twice impossible;
-- resuming fills in the missing keys.
CREATE TABLE IF NOT EXISTS campaign_run_name (
    name_id INTEGER PRIMARY KEY,
    name    TEXT NOT NULL UNIQUE          -- the campaign file's name key
);
CREATE TABLE IF NOT EXISTS campaign_run_experiment (
    experiment_id INTEGER PRIMARY KEY,
    name          TEXT NOT NULL UNIQUE    -- the section that asked for the run
);
CREATE TABLE IF NOT EXISTS campaign_run_data (
    run_id        INTEGER PRIMARY KEY REFERENCES run_data(run_id),
    name_id       INTEGER NOT NULL REFERENCES campaign_run_name(name_id),
    run_key       BLOB NOT NULL,          -- SHA-256 of the run identity (core/campaign/campaign.hpp)
    run_index     INTEGER NOT NULL,       -- position in the campaign's expansion
    experiment_id INTEGER NOT NULL REFERENCES campaign_run_experiment(experiment_id),
    UNIQUE (name_id, run_key)
);
CREATE INDEX IF NOT EXISTS campaign_run_by_index ON campaign_run_data(name_id, run_index);
CREATE VIEW IF NOT EXISTS campaign_run AS
    SELECT n.name AS campaign_name, lower(hex(d.run_key)) AS run_key, d.run_id, d.run_index,
           e.name AS experiment
    FROM campaign_run_data d JOIN campaign_run_name n ON n.name_id = d.name_id
    JOIN campaign_run_experiment e ON e.experiment_id = d.experiment_id;
-- The version-2 tables, as views: same names, columns, rows and value types.
CREATE VIEW IF NOT EXISTS run AS
    SELECT r.run_id, r.campaign_id, r.run_number, s.seed, s.scenario, s.scenario_hash, s.robots,
           s.policy, s.policy_version, s.policy_sha256, s.policy_config, r.status,
           r.completion_time, r.wait_steps, r.events, r.decisions, r.invalid_actions,
           r.trace_hash, r.wall_time, s.policy_path
    FROM run_data r JOIN setup s ON s.setup_id = r.setup_id;
CREATE VIEW IF NOT EXISTS run_param AS
    SELECT r.run_id, p.name, p.value
    FROM run_data r JOIN setup s ON s.setup_id = r.setup_id
    JOIN param_set_row p ON p.param_set_id = s.param_set_id;
CREATE VIEW IF NOT EXISTS lower_bound AS
    SELECT r.run_id, 'ideal' AS name, s.bound_ideal AS value
      FROM run_data r JOIN setup s ON s.setup_id = r.setup_id WHERE s.bound_ideal IS NOT NULL
    UNION ALL SELECT r.run_id, 'greedy', s.bound_greedy
      FROM run_data r JOIN setup s ON s.setup_id = r.setup_id WHERE s.bound_greedy IS NOT NULL
    UNION ALL SELECT r.run_id, 'dqn', s.bound_dqn
      FROM run_data r JOIN setup s ON s.setup_id = r.setup_id WHERE s.bound_dqn IS NOT NULL
    UNION ALL SELECT run_id, name, value FROM lower_bound_extra;
CREATE VIEW IF NOT EXISTS scalar AS
    SELECT run_id, 'hold_steps' AS name, hold_steps AS value FROM run_data WHERE hold_steps IS NOT NULL
    UNION ALL SELECT run_id, 'rounds', rounds FROM run_data WHERE rounds IS NOT NULL
    UNION ALL SELECT run_id, 'total_load', total_load FROM run_data WHERE total_load IS NOT NULL
    UNION ALL SELECT run_id, 'rejected_out_of_range', rejected_out_of_range FROM run_data WHERE rejected_out_of_range IS NOT NULL
    UNION ALL SELECT run_id, 'rejected_task_not_free', rejected_task_not_free FROM run_data WHERE rejected_task_not_free IS NOT NULL
    UNION ALL SELECT run_id, 'rejected_abandons_task', rejected_abandons_task FROM run_data WHERE rejected_abandons_task IS NOT NULL
    UNION ALL SELECT run_id, 'comm_rounds', comm_rounds FROM run_data WHERE comm_rounds IS NOT NULL
    UNION ALL SELECT run_id, 'messages_sent', messages_sent FROM run_data WHERE messages_sent IS NOT NULL
    UNION ALL SELECT run_id, 'messages_delivered', messages_delivered FROM run_data WHERE messages_delivered IS NOT NULL
    UNION ALL SELECT run_id, 'messages_lost', messages_lost FROM run_data WHERE messages_lost IS NOT NULL
    UNION ALL SELECT run_id, 'transmissions', transmissions FROM run_data WHERE transmissions IS NOT NULL
    UNION ALL SELECT run_id, 'collisions', collisions FROM run_data WHERE collisions IS NOT NULL
    UNION ALL SELECT run_id, 'bytes', bytes FROM run_data WHERE bytes IS NOT NULL
    UNION ALL SELECT run_id, 'round_latency_mean', round_latency_mean FROM run_data WHERE round_latency_mean IS NOT NULL
    UNION ALL SELECT run_id, 'round_latency_p95', round_latency_p95 FROM run_data WHERE round_latency_p95 IS NOT NULL
    UNION ALL SELECT run_id, 'protocol_wait_steps', protocol_wait_steps FROM run_data WHERE protocol_wait_steps IS NOT NULL
    UNION ALL SELECT run_id, 'stale_decisions', stale_decisions FROM run_data WHERE stale_decisions IS NOT NULL
    UNION ALL SELECT run_id, 'estimated_actions', estimated_actions FROM run_data WHERE estimated_actions IS NOT NULL
    UNION ALL SELECT run_id, 'robot_failures', robot_failures FROM run_data WHERE robot_failures IS NOT NULL
    UNION ALL SELECT run_id, 'repairs', repairs FROM run_data WHERE repairs IS NOT NULL
    UNION ALL SELECT run_id, 'tasks_lost', tasks_lost FROM run_data WHERE tasks_lost IS NOT NULL
    UNION ALL SELECT run_id, 'tasks_released', tasks_released FROM run_data WHERE tasks_released IS NOT NULL
    UNION ALL SELECT run_id, 'work_lost_steps', work_lost_steps FROM run_data WHERE work_lost_steps IS NOT NULL
    UNION ALL SELECT run_id, 'splits', splits FROM run_data WHERE splits IS NOT NULL
    UNION ALL SELECT run_id, 'split_steps', split_steps FROM run_data WHERE split_steps IS NOT NULL
    UNION ALL SELECT run_id, 'split_max_steps', split_max_steps FROM run_data WHERE split_max_steps IS NOT NULL
    UNION ALL SELECT run_id, name, value FROM scalar_extra;
