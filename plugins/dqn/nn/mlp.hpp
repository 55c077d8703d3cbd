// plugins/dqn/nn/mlp.hpp — a small multilayer perceptron in Eigen, with Adam and a
// Double-DQN update (§IV-D: 128-64-32-32 LeakyReLU, Huber loss, target network).
//
// Parameters live in one contiguous vector (theta), laid out layer by layer as
// W_l (column-major, out x in) then b_l. Gradients and Adam moments use the same
// layout, so Adam, the target-network copy and (de)serialisation are whole-vector
// operations. Everything is float and single-threaded: same seed, same bytes.
//
//   Mlp net({16, 128, 64, 32, 32, 10});
//   net.init(rng);
//   const Eigen::VectorXf& q = net.forward1(state);   // one state, no allocation
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include <seqalloc/random.hpp>

namespace seqalloc::dqn {

using Mat = Eigen::MatrixXf;
using Vec = Eigen::VectorXf;

class Mlp {
public:
    Mlp() = default;
    explicit Mlp(std::vector<int> sizes, float leak = 0.01f);

    // PyTorch's nn.Linear default: W, b ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)).
    void init(Rng& rng);

    const std::vector<int>& sizes() const noexcept { return sizes_; }
    int inputs() const noexcept { return sizes_.front(); }
    int outputs() const noexcept { return sizes_.back(); }
    int layers() const noexcept { return static_cast<int>(sizes_.size()) - 1; }
    float leak() const noexcept { return leak_; }
    Eigen::Index parameter_count() const noexcept { return theta_.size(); }

    Vec& theta() noexcept { return theta_; }
    const Vec& theta() const noexcept { return theta_; }
    Vec& grad() noexcept { return grad_; }

    Eigen::Map<Mat> W(int l) { return {theta_.data() + w_off_[l], sizes_[l + 1], sizes_[l]}; }
    Eigen::Map<const Mat> W(int l) const {
        return {theta_.data() + w_off_[l], sizes_[l + 1], sizes_[l]};
    }
    Eigen::Map<Vec> b(int l) { return {theta_.data() + b_off_[l], sizes_[l + 1]}; }
    Eigen::Map<const Vec> b(int l) const { return {theta_.data() + b_off_[l], sizes_[l + 1]}; }
    Eigen::Map<Mat> dW(int l) { return {grad_.data() + w_off_[l], sizes_[l + 1], sizes_[l]}; }
    Eigen::Map<Vec> db(int l) { return {grad_.data() + b_off_[l], sizes_[l + 1]}; }

    // One state (column vector); returns the output layer. Reuses internal buffers.
    const Vec& forward1(const Eigen::Ref<const Vec>& x);
    // Many states at once, one per column of X (inputs x B): column b of the result is
    // bit-identical to forward1(X.col(b)). Each output sums its inputs in the order of
    // Eigen's matrix-vector kernel (sequentially, in blocks of 16 inputs for layers with 128 or
    // more), vectorised across the B states, so the weights are read once for all B
    // (tests/test_dqn_nn.cpp checks the identity). Reuses internal buffers.
    const Mat& forward_many(const Eigen::Ref<const Mat>& X);
    // A batch, one state per column; keeps the activations for backward().
    const Mat& forward(const Eigen::Ref<const Mat>& X);
    // Given dLoss/dOutput for the batch of the last forward(), sets grad() (overwrites).
    void backward(const Eigen::Ref<const Mat>& dout);

private:
    std::vector<int> sizes_;
    float leak_ = 0.01f;
    std::vector<Eigen::Index> w_off_, b_off_;
    Vec theta_, grad_;
    std::vector<Vec> a1_;              // forward1 buffers
    std::vector<float> m_in_, m_out_;  // forward_many buffers (one state after another)
    Mat m_q_;
    std::vector<Mat> z_;  // pre-activations per layer (batch)
    std::vector<Mat> a_;  // activations; a_[0] = input
    Mat delta_;
};

struct AdamConfig {
    float lr = 1e-3f, beta1 = 0.9f, beta2 = 0.999f, eps = 1e-8f;
};

// Adam (Kingma & Ba 2015) exactly as torch.optim.Adam without weight decay:
//   m = b1 m + (1-b1) g;  v = b2 v + (1-b2) g^2;
//   p -= lr * (m / (1-b1^t)) / (sqrt(v / (1-b2^t)) + eps)
class Adam {
public:
    Adam() = default;
    Adam(Eigen::Index n, AdamConfig cfg) : cfg_(cfg), m_(Vec::Zero(n)), v_(Vec::Zero(n)) {}
    void step(Vec& theta, const Vec& g);
    std::int64_t steps() const noexcept { return t_; }

private:
    AdamConfig cfg_;
    Vec m_, v_;
    std::int64_t t_ = 0;
};

// Huber (smooth L1, delta = 1) of residual d, and its derivative.
inline float huber(float d) noexcept {
    const float a = d < 0 ? -d : d;
    return a <= 1.0f ? 0.5f * d * d : a - 0.5f;
}
inline float huber_grad(float d) noexcept {
    return d > 1.0f ? 1.0f : (d < -1.0f ? -1.0f : d);
}

// A minibatch of SMDP transitions, one per column / entry.
struct Batch {
    Mat s, s2;                // state, next state (inputs x B)
    std::vector<int> a;       // action index
    std::vector<float> r;     // (discounted) reward accumulated over the action
    std::vector<float> disc;  // discount applied to the bootstrap: gamma^tau (0 when terminal)
    // Demonstrations (DQfD, Hester et al. 2018): with margin > 0, the large-margin loss
    // max_a [Q(s,a) + margin (a != a_E)] - Q(s, a_E) is added for every entry with demo != 0.
    std::vector<std::uint8_t> demo;
    float margin = 0;
};

// Double DQN (van Hasselt, Guez, Silver 2016):
//   y = r + disc * Q_target(s', argmax_a Q_policy(s', a)).
// One Adam step on the mean Huber loss of Q_policy(s, a) - y (plus the demonstrations' margin
// loss, Batch::margin). Returns the loss.
class DoubleDqn {
public:
    DoubleDqn(Mlp policy, AdamConfig adam, int target_every = 10);
    float update(const Batch& batch);
    Mlp& policy() noexcept { return policy_; }
    const Mlp& target() const noexcept { return target_; }
    std::int64_t updates() const noexcept { return updates_; }

private:
    float margin_loss(const Batch& batch, const Mat& q, float invB);

    Mlp policy_, target_;
    Adam adam_;
    int target_every_;
    std::int64_t updates_ = 0;
    Mat dout_;
};

}  // namespace seqalloc::dqn
