#include "nn/mlp.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace seqalloc::dqn {

Mlp::Mlp(std::vector<int> sizes, float leak) : sizes_(std::move(sizes)), leak_(leak) {
    if (sizes_.size() < 2)
        throw std::invalid_argument("an MLP needs at least an input and an output layer");
    Eigen::Index off = 0;
    for (std::size_t l = 0; l + 1 < sizes_.size(); ++l) {
        if (sizes_[l] <= 0 || sizes_[l + 1] <= 0)
            throw std::invalid_argument("MLP layer sizes must be positive");
        w_off_.push_back(off);
        off += static_cast<Eigen::Index>(sizes_[l]) * sizes_[l + 1];
        b_off_.push_back(off);
        off += sizes_[l + 1];
    }
    theta_ = Vec::Zero(off);
    grad_ = Vec::Zero(off);
    a1_.resize(sizes_.size());
    for (std::size_t l = 0; l < sizes_.size(); ++l) a1_[l] = Vec::Zero(sizes_[l]);
    z_.resize(sizes_.size());
    a_.resize(sizes_.size());
}

void Mlp::init(Rng& rng) {
    for (int l = 0; l < layers(); ++l) {
        const float bound =
            1.0f / std::sqrt(static_cast<float>(sizes_[static_cast<std::size_t>(l)]));
        auto w = W(l);
        for (Eigen::Index j = 0; j < w.cols(); ++j)
            for (Eigen::Index i = 0; i < w.rows(); ++i)
                w(i, j) = bound * static_cast<float>(2.0 * rng.uniform() - 1.0);
        auto bb = b(l);
        for (Eigen::Index i = 0; i < bb.size(); ++i)
            bb(i) = bound * static_cast<float>(2.0 * rng.uniform() - 1.0);
    }
}

const Vec& Mlp::forward1(const Eigen::Ref<const Vec>& x) {
    a1_[0] = x;
    const int L = layers();
    for (int l = 0; l < L; ++l) {
        Vec& out = a1_[static_cast<std::size_t>(l + 1)];
        out.noalias() = W(l) * a1_[static_cast<std::size_t>(l)];
        out += b(l);
        if (l + 1 < L) out = out.cwiseMax(leak_ * out);  // LeakyReLU (0 < leak < 1)
    }
    return a1_.back();
}

namespace {

// One layer of forward_many: out = W in + b (then LeakyReLU unless last) for B states, one
// per column (in: cols x B, out: rows x B, column-major). Per output and state the sum runs
// over the inputs in the order of Eigen 3.4's column-major matrix-vector product: a partial
// sum per block of columns (all of them when fewer than 128, else 16), each block's sum then
// added to the result (0 + c for the first block), then the bias; mul and add rounded
// separately, as Eigen's pmadd without FMA (and both fused with -mfma: the compiler contracts
// these too). Vectorised over the outputs, as Eigen's kernel; a column of W serves all B.
using F4 = float __attribute__((vector_size(16)));  // GCC vector extension: one SSE packet

// Rows i0 .. i0 + 4P - 1 of one state: out += sum over j in [j2, jend) of W(i, j) x[j], the sum
// kept in 4P lanes (registers) as Eigen's kernel keeps it: c = c + w * x, lane by lane, from 0.
template <int P>
inline void rows(const float* w, std::size_t ur, int j2, int jend, const float* x, float* out,
                 std::size_t i0) noexcept {
    F4 acc[P] = {};
    for (int j = j2; j < jend; ++j) {
        const F4 xv = {x[j], x[j], x[j], x[j]};
        const float* wj = w + static_cast<std::size_t>(j) * ur + i0;
        for (int p = 0; p < P; ++p) {
            F4 wv;
            std::memcpy(&wv, wj + 4 * p, sizeof wv);
            acc[p] = acc[p] + wv * xv;
        }
    }
    for (int p = 0; p < P; ++p) {
        F4 o;
        std::memcpy(&o, out + i0 + 4 * p, sizeof o);
        o = acc[p] + o;
        std::memcpy(out + i0 + 4 * p, &o, sizeof o);
    }
}

// One layer of forward_many: out = W in + b (then LeakyReLU unless last) for B states, one
// per column (in: cols x B, out: rows x B, column-major). Per output and state the sum runs
// over the inputs in the order of Eigen 3.4's column-major matrix-vector product: a partial
// sum per block of columns (all of them when fewer than 128, else 16), each block's sum then
// added to the result (0 + c for the first block), then the bias; mul and add rounded
// separately, as Eigen's pmadd without FMA (and both fused with -mfma: the compiler contracts
// these too). Rows in chunks of 32 and 4 kept in registers, as in Eigen's kernel.
void layer_many(const float* w, const float* bias, int rows_, int cols, int B, const float* in,
                float* out, bool relu, float leak) {
    const auto ur = static_cast<std::size_t>(rows_), uc = static_cast<std::size_t>(cols);
    std::fill(out, out + ur * static_cast<std::size_t>(B), 0.0f);
    const int block =
        cols < 128 ? cols : (rows_ * static_cast<int>(sizeof(float)) < 32000 ? 16 : 4);
    for (int j2 = 0; j2 < cols; j2 += block) {
        const int jend = std::min(j2 + block, cols);
        for (int s = 0; s < B; ++s) {
            const float* x = in + static_cast<std::size_t>(s) * uc;
            float* o = out + static_cast<std::size_t>(s) * ur;
            std::size_t i = 0;
            for (; i + 32 <= ur; i += 32) rows<8>(w, ur, j2, jend, x, o, i);
            for (; i + 4 <= ur; i += 4) rows<1>(w, ur, j2, jend, x, o, i);
            for (; i < ur; ++i) {
                float c = 0.0f;
                for (int j = j2; j < jend; ++j)
                    c = c + w[static_cast<std::size_t>(j) * ur + i] * x[j];
                o[i] = c + o[i];
            }
        }
    }
    for (int s = 0; s < B; ++s) {
        float* o = out + static_cast<std::size_t>(s) * ur;
        for (std::size_t i = 0; i < ur; ++i) {
            const float y = o[i] + bias[i];
            o[i] = relu ? std::max(y, leak * y) : y;
        }
    }
}

}  // namespace

const Mat& Mlp::forward_many(const Eigen::Ref<const Mat>& X) {
    const int B = static_cast<int>(X.cols());
    int widest = 0;
    for (int s : sizes_) widest = std::max(widest, s);
    const std::size_t cap = static_cast<std::size_t>(widest) * static_cast<std::size_t>(B);
    if (m_in_.size() < cap) m_in_.resize(cap), m_out_.resize(cap);
    for (int s = 0; s < B; ++s)
        for (int j = 0; j < inputs(); ++j)
            m_in_[static_cast<std::size_t>(s) * static_cast<std::size_t>(inputs()) +
                  static_cast<std::size_t>(j)] = X(j, s);
    const int L = layers();
    for (int l = 0; l < L; ++l) {
        const auto ul = static_cast<std::size_t>(l);
        layer_many(theta_.data() + w_off_[ul], theta_.data() + b_off_[ul], sizes_[ul + 1],
                   sizes_[ul], B, m_in_.data(), m_out_.data(), l + 1 < L, leak_);
        std::swap(m_in_, m_out_);
    }
    m_q_ = Eigen::Map<const Mat>(m_in_.data(), outputs(), B);
    return m_q_;
}

const Mat& Mlp::forward(const Eigen::Ref<const Mat>& X) {
    a_[0] = X;
    const int L = layers();
    for (int l = 0; l < L; ++l) {
        const auto ul = static_cast<std::size_t>(l);
        Mat& z = z_[ul + 1];
        z.noalias() = W(l) * a_[ul];
        z.colwise() += b(l);
        if (l + 1 < L)
            a_[ul + 1] = z.cwiseMax(leak_ * z);
        else
            a_[ul + 1] = z;
    }
    return a_.back();
}

void Mlp::backward(const Eigen::Ref<const Mat>& dout) {
    const int L = layers();
    delta_ = dout;  // dLoss/dz of the last (linear) layer
    for (int l = L - 1; l >= 0; --l) {
        const auto ul = static_cast<std::size_t>(l);
        dW(l).noalias() = delta_ * a_[ul].transpose();
        db(l) = delta_.rowwise().sum();
        if (l > 0) {
            Mat prev = W(l).transpose() * delta_;
            // LeakyReLU'(z) = 1 for z > 0, leak otherwise
            delta_ = (z_[ul].array() > 0.0f).select(prev.array(), leak_ * prev.array()).matrix();
        }
    }
}

void Adam::step(Vec& theta, const Vec& g) {
    ++t_;
    m_ = cfg_.beta1 * m_ + (1.0f - cfg_.beta1) * g;
    v_ = cfg_.beta2 * v_ + (1.0f - cfg_.beta2) * g.cwiseProduct(g);
    const float bc1 = 1.0f - std::pow(cfg_.beta1, static_cast<float>(t_));
    const float bc2 = 1.0f - std::pow(cfg_.beta2, static_cast<float>(t_));
    theta.array() -= cfg_.lr * (m_.array() / bc1) / ((v_.array() / bc2).sqrt() + cfg_.eps);
}

DoubleDqn::DoubleDqn(Mlp policy, AdamConfig adam, int target_every)
    : policy_(std::move(policy)),
      target_(policy_),
      adam_(policy_.parameter_count(), adam),
      target_every_(target_every) {}

// The large-margin loss of the demonstrations and its gradient (added to dout_).
float DoubleDqn::margin_loss(const Batch& batch, const Mat& q, float invB) {
    float loss = 0;
    for (Eigen::Index j = 0; j < q.cols(); ++j) {
        const auto uj = static_cast<std::size_t>(j);
        if (!batch.demo[uj]) continue;
        const int shown = batch.a[uj];
        Eigen::Index top = shown;
        float best = q(shown, j);
        for (Eigen::Index a = 0; a < q.rows(); ++a) {
            const float v = q(a, j) + (a == shown ? 0.0f : batch.margin);
            if (v > best) {
                best = v;
                top = a;
            }
        }
        if (top == shown) continue;  // the shown action leads by the margin: no loss
        loss += best - q(shown, j);
        dout_(top, j) += invB;
        dout_(shown, j) -= invB;
    }
    return loss;
}

float DoubleDqn::update(const Batch& batch) {
    const auto B = batch.s.cols();
    // Double Q: the policy network picks a', the target network values it.
    const Mat& q_next_policy = policy_.forward(batch.s2);
    std::vector<int> best(static_cast<std::size_t>(B));
    for (Eigen::Index j = 0; j < B; ++j) {
        Eigen::Index arg = 0;
        q_next_policy.col(j).maxCoeff(&arg);
        best[static_cast<std::size_t>(j)] = static_cast<int>(arg);
    }
    const Mat& q_next_target = target_.forward(batch.s2);
    std::vector<float> y(static_cast<std::size_t>(B));
    for (Eigen::Index j = 0; j < B; ++j) {
        const auto uj = static_cast<std::size_t>(j);
        y[uj] = batch.r[uj] + batch.disc[uj] * q_next_target(best[uj], j);
    }
    const Mat& q = policy_.forward(batch.s);
    dout_.setZero(q.rows(), B);
    float loss = 0;
    const float invB = 1.0f / static_cast<float>(B);
    for (Eigen::Index j = 0; j < B; ++j) {
        const auto uj = static_cast<std::size_t>(j);
        const float d = q(batch.a[uj], j) - y[uj];
        loss += huber(d);
        dout_(batch.a[uj], j) = huber_grad(d) * invB;
    }
    if (batch.margin > 0 && !batch.demo.empty()) loss += margin_loss(batch, q, invB);
    policy_.backward(dout_);
    adam_.step(policy_.theta(), policy_.grad());
    ++updates_;
    if (target_every_ > 0 && updates_ % target_every_ == 0) target_.theta() = policy_.theta();
    return loss * invB;
}

}  // namespace seqalloc::dqn
