// results/experience_store.hpp — training experience and trained models in the results
// database (tables `model` and `experience`, created here; docs/dqn.md).
//
//   ExperienceStore xs(store.db());               // CREATE TABLE IF NOT EXISTS ...
//   auto id = xs.add_model(campaign_id, info);
//   xs.add_experience(id, transitions);          // inside the caller's transaction
//
// Training run numbers are kTrainingRunBase + i (>= 2^63, beyond SQLite's signed
// INTEGER): the `experience.run_index` column stores i, with `seed` the training seed.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "seqalloc/trainer.hpp"

namespace SQLite {
class Database;
}

namespace seqalloc {

struct ModelRecord {
    std::string path, sha256, policy, policy_version, policy_config;
    std::string scenario, scenario_hash;
    std::uint64_t seed = 0;
    std::int64_t tuples = 0, updates = 0;
    double train_seconds = 0;
    std::string header;         // the model's own header text
    std::string parent_sha256;  // the model it was fine-tuned from (init=); empty: none
};

class ExperienceStore {
public:
    explicit ExperienceStore(SQLite::Database& db);
    std::int64_t add_model(std::int64_t campaign_id, const ModelRecord& m);
    void add_experience(std::int64_t model_id, std::uint64_t seed,
                        const std::vector<Transition>& ts);

private:
    SQLite::Database& db_;
};

}  // namespace seqalloc
