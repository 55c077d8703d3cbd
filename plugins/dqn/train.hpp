// plugins/dqn/train.hpp — the DQN's offline trainer (train.cpp), as the plugin exports it.
#pragma once
#include <seqalloc/trainer.hpp>

namespace seqalloc::dqn {

// The trainer of `seqalloc train --policy dqn` (docs/dqn.md): greedy tuples, Double DQN
// updates, epsilon-greedy rounds, model selection, policy-iteration rounds.
const seqalloc_trainer_v1* trainer();

}  // namespace seqalloc::dqn
