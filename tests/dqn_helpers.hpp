// tests/dqn_helpers.hpp — DQN models for tests that need one without training it.
#pragma once
#include <string>
#include <vector>

#include "model.hpp"  // plugins/dqn (the tests that include this link seqalloc_dqn_nn)
#include "seqalloc/random.hpp"

namespace seqalloc::test {

// A model for reach k with random weights (Rng(seed)) and the given hidden layer sizes, saved
// at `path`: its choices are arbitrary but valid inputs for the plugin.
inline std::string write_random_model(const std::string& path, std::uint64_t seed, int k,
                                      const std::vector<int>& hidden) {
    dqn::Model m;
    m.header = {{"state", dqn::kStateDef},
                {"actions", dqn::kActionDef},
                {"k", std::to_string(k)},
                {"load_scale", "25"},
                {"leak", "0.01"}};
    std::vector<int> sizes = {3 * k + 4};
    sizes.insert(sizes.end(), hidden.begin(), hidden.end());
    sizes.push_back(2 * (k + 1));
    m.net = dqn::Mlp(sizes, 0.01f);
    Rng rng(seed);
    m.net.init(rng);
    dqn::save_model(m, path);
    return path;
}

}  // namespace seqalloc::test
