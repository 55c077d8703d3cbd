// seqalloc/fig7_state.hpp — the partitioned local state of Fig. 7 (§IV-C), 3k+4 values: the DQN
// policy's input (plugins/dqn) and the state of seqalloc.env.PipelineEnv (python/), one encoder.
//
//   [0..3]        committed positions (hop_target) of the 2nd and 1st nearest robot behind and the
//                 1st and 2nd nearest ahead, minus my position, divided by k. A missing
//                 neighbour is encoded as -(2k+1)/k behind and +(2k+1)/k ahead: one segment
//                 beyond the farthest a connected neighbour can be (2k).
//   [4..k+3]      loads of the k segments behind me, p-k .. p-1
//   [k+4..3k+3]   loads of my own segment and the 2k-1 ahead, p .. p+2k-1
//   A load is 0 when the task is done (or the segment holds none: segment 0 and before),
//   the prior expectation E[m_s] = (1-p_lek) mu_s + p_lek mu_lek when free, minus the
//   prior when assigned to a robot but unfinished, and -2 beyond the end of the
//   pipeline (no segment there); loads are divided by load_scale (mu_h of the training
//   scenario). The realised load of an unfinished task is not in an Observation at all.
#pragma once
#include "seqalloc/trainer.hpp"

namespace seqalloc::dqn {

class Fig7Encoder final : public StateEncoder {
public:
    Fig7Encoder(int k, double load_scale) : k_(k), load_scale_(load_scale) {}
    int size() const override { return 3 * k_ + 4; }
    int k() const noexcept { return k_; }
    double load_scale() const noexcept { return load_scale_; }

    void encode(const Observation& obs, float* out) const override {
        const int p = obs.position();
        const double kk = k_;
        const double missing = (2.0 * k_ + 1.0) / kk;
        const RobotView* b2 = obs.nearest_behind(2);
        const RobotView* b1 = obs.nearest_behind(1);
        const RobotView* f1 = obs.nearest_ahead(1);
        const RobotView* f2 = obs.nearest_ahead(2);
        out[0] = static_cast<float>(b2 ? (b2->hop_target - p) / kk : -missing);
        out[1] = static_cast<float>(b1 ? (b1->hop_target - p) / kk : -missing);
        out[2] = static_cast<float>(f1 ? (f1->hop_target - p) / kk : missing);
        out[3] = static_cast<float>(f2 ? (f2->hop_target - p) / kk : missing);
        int i = 4;
        for (int s = p - k_; s < p + 2 * k_; ++s) out[i++] = static_cast<float>(load(obs, s));
    }

    double load(const Observation& obs, int s) const noexcept {
        if (s > obs.segments()) return -2.0;
        if (s <= 0) return 0.0;
        switch (obs.status(s)) {
            case TaskStatus::done:
            case TaskStatus::lost:  // nothing to do there (robot failures, docs/model.md)
                return 0.0;
            case TaskStatus::assigned:
                return -obs.scenario->expected_load(s) / load_scale_;
            case TaskStatus::free:
                break;
        }
        return obs.scenario->expected_load(s) / load_scale_;
    }

private:
    int k_;
    double load_scale_;
};

}  // namespace seqalloc::dqn
