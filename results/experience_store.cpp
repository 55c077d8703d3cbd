#include "results/experience_store.hpp"

#include <SQLiteCpp/SQLiteCpp.h>

namespace seqalloc {

namespace {
const char* kSchema = R"SQL(
CREATE TABLE IF NOT EXISTS model (
    model_id       INTEGER PRIMARY KEY,
    campaign_id    INTEGER NOT NULL REFERENCES campaign(campaign_id),
    path           TEXT NOT NULL,
    sha256         TEXT NOT NULL,        -- of the model file
    policy         TEXT NOT NULL,
    policy_version TEXT NOT NULL,
    policy_config  TEXT NOT NULL,        -- training options k=v;k=v
    scenario       TEXT NOT NULL,
    scenario_hash  TEXT NOT NULL,
    seed           INTEGER NOT NULL,     -- training seed
    tuples         INTEGER NOT NULL,
    updates        INTEGER NOT NULL,
    train_seconds  REAL NOT NULL,
    header         TEXT NOT NULL,
    parent_sha256  TEXT                  -- of the model it was fine-tuned from (init=), or NULL
);
CREATE TABLE IF NOT EXISTS experience (
    experience_id  INTEGER PRIMARY KEY,
    model_id       INTEGER NOT NULL REFERENCES model(model_id),
    seed           INTEGER NOT NULL,     -- training seed
    run_index      INTEGER NOT NULL,     -- training run = 2^63 + run_index
    robot          INTEGER NOT NULL,
    time           REAL NOT NULL,        -- decision time, steps
    state          BLOB NOT NULL,        -- float32 little-endian
    action         INTEGER NOT NULL,     -- 2*eta1 + eta2
    reward         REAL NOT NULL,        -- task units + segments over the action
    reward_disc    REAL NOT NULL,        -- per-step discounted sum
    duration       REAL NOT NULL,        -- steps until the robot's next decision
    next_state     BLOB NOT NULL,
    terminal       INTEGER NOT NULL
);
CREATE INDEX IF NOT EXISTS experience_by_model ON experience(model_id);
)SQL";
}  // namespace

ExperienceStore::ExperienceStore(SQLite::Database& db) : db_(db) {
    db_.exec(kSchema);
    // A model table made before parent_sha256 existed gets the column (NULL for its rows).
    SQLite::Statement has(db_,
                          "SELECT 1 FROM pragma_table_info('model') WHERE name = 'parent_sha256'");
    if (!has.executeStep()) db_.exec("ALTER TABLE model ADD COLUMN parent_sha256 TEXT");
}

std::int64_t ExperienceStore::add_model(std::int64_t campaign_id, const ModelRecord& m) {
    SQLite::Statement st(db_,
                         "INSERT INTO model (campaign_id, path, sha256, policy, policy_version, "
                         "policy_config, scenario, "
                         "scenario_hash, seed, tuples, updates, train_seconds, header, "
                         "parent_sha256) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
    int i = 1;
    st.bind(i++, static_cast<std::int64_t>(campaign_id));
    st.bind(i++, m.path);
    st.bind(i++, m.sha256);
    st.bind(i++, m.policy);
    st.bind(i++, m.policy_version);
    st.bind(i++, m.policy_config);
    st.bind(i++, m.scenario);
    st.bind(i++, m.scenario_hash);
    st.bind(i++, static_cast<std::int64_t>(m.seed));
    st.bind(i++, static_cast<std::int64_t>(m.tuples));
    st.bind(i++, static_cast<std::int64_t>(m.updates));
    st.bind(i++, m.train_seconds);
    st.bind(i++, m.header);
    if (m.parent_sha256.empty())
        st.bind(i++);  // NULL: trained from scratch
    else
        st.bind(i++, m.parent_sha256);
    st.exec();
    return db_.getLastInsertRowid();
}

void ExperienceStore::add_experience(std::int64_t model_id, std::uint64_t seed,
                                     const std::vector<Transition>& ts) {
    SQLite::Statement st(
        db_,
        "INSERT INTO experience (model_id, seed, run_index, robot, time, state, action, reward, "
        "reward_disc, duration, next_state, terminal) VALUES (?,?,?,?,?,?,?,?,?,?,?,?)");
    for (const Transition& t : ts) {
        int i = 1;
        st.bind(i++, static_cast<std::int64_t>(model_id));
        st.bind(i++, static_cast<std::int64_t>(seed));
        st.bind(i++, static_cast<std::int64_t>(t.run - kTrainingRunBase));
        st.bind(i++, t.robot);
        st.bind(i++, t.time);
        st.bind(i++, t.state.data(), static_cast<int>(t.state.size() * sizeof(float)));
        st.bind(i++, t.action);
        st.bind(i++, t.reward);
        st.bind(i++, t.reward_disc);
        st.bind(i++, t.duration);
        st.bind(i++, t.next_state.data(), static_cast<int>(t.next_state.size() * sizeof(float)));
        st.bind(i++, t.terminal ? 1 : 0);
        st.exec();
        st.reset();
    }
}

}  // namespace seqalloc
