// The DQN network: gradients, Adam, Double DQN on a chain, the model file.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "model.hpp"
#include "nn/mlp.hpp"

using namespace seqalloc;
using namespace seqalloc::dqn;

namespace {
Mat random_mat(Rng& rng, int r, int c) {
    Mat m(r, c);
    for (int j = 0; j < c; ++j)
        for (int i = 0; i < r; ++i) m(i, j) = static_cast<float>(rng.normal());
    return m;
}
double weighted(Mlp& net, const Mat& X, const Mat& w) {
    const Mat& y = net.forward(X);
    return static_cast<double>((y.array() * w.array()).sum());
}
Model small_model(int k, std::uint64_t seed) {
    Model m;
    m.header = {{"state", kStateDef}, {"actions", kActionDef}, {"k", std::to_string(k)},
                {"load_scale", "25"}, {"leak", "0.01"},        {"seed", std::to_string(seed)}};
    m.net = Mlp({3 * k + 4, 16, 8, 2 * (k + 1)}, 0.01f);
    Rng rng(seed);
    m.net.init(rng);
    return m;
}
}  // namespace

TEST_CASE("backpropagation matches central finite differences", "[dqn][nn]") {
    Rng rng(7);
    Mlp net({5, 7, 6, 4, 3}, 0.1f);
    net.init(rng);
    const Mat X = random_mat(rng, 5, 4);
    const Mat w = random_mat(rng, 3, 4);
    net.forward(X);
    net.backward(w);  // d(sum w.*y)/dy = w
    const Vec g = net.grad();
    // Central differences in float; a step that crosses a LeakyReLU kink is not a
    // gradient error, so the test counts mismatches and allows a tiny fraction.
    const float h = 2e-3f;
    double worst = 0;
    int bad = 0;
    for (Eigen::Index i = 0; i < net.parameter_count(); ++i) {
        const float keep = net.theta()(i);
        net.theta()(i) = keep + h;
        const double up = weighted(net, X, w);
        net.theta()(i) = keep - h;
        const double down = weighted(net, X, w);
        net.theta()(i) = keep;
        const double fd = (up - down) / (2.0 * h);
        const double err = std::abs(fd - g(i)) / std::max(1.0, std::abs(fd));
        worst = std::max(worst, err);
        bad += err > 5e-3;
    }
    INFO("worst relative error " << worst << ", " << bad << " of " << net.parameter_count()
                                 << " over 5e-3");
    CHECK(bad <= net.parameter_count() / 100);
    CHECK(worst < 0.1);
}

TEST_CASE("an Adam step matches the hand-computed one", "[dqn][nn]") {
    AdamConfig cfg;
    cfg.lr = 0.1f;
    Adam adam(2, cfg);
    Vec theta(2), g(2);
    theta << 1.0f, -2.0f;
    g << 0.5f, -0.1f;
    adam.step(theta, g);
    // Step 1: m = 0.1 g, v = 0.001 g^2, mhat = g, vhat = g^2: theta -= lr * g / (|g| + eps).
    CHECK(theta(0) == Approx(1.0 - 0.1 * 0.5 / (0.5 + 1e-8)).epsilon(1e-6));
    CHECK(theta(1) == Approx(-2.0 + 0.1 * 0.1 / (0.1 + 1e-8)).epsilon(1e-6));
    Vec g2(2);
    g2 << -0.2f, 0.3f;
    const Vec before = theta;
    adam.step(theta, g2);
    for (int i = 0; i < 2; ++i) {
        const double m = 0.9 * 0.1 * g(i) + 0.1 * g2(i);
        const double v = 0.999 * 0.001 * g(i) * g(i) + 0.001 * g2(i) * g2(i);
        const double mhat = m / (1 - 0.81), vhat = v / (1 - 0.999 * 0.999);
        CHECK(theta(i) == Approx(before(i) - 0.1 * mhat / (std::sqrt(vhat) + 1e-8)).epsilon(1e-5));
    }
}

TEST_CASE("Huber loss and its gradient", "[dqn][nn]") {
    CHECK(huber(0.5f) == Approx(0.125));
    CHECK(huber(-3.0f) == Approx(2.5));
    CHECK(huber_grad(0.25f) == Approx(0.25));
    CHECK(huber_grad(-7.0f) == Approx(-1.0));
}

TEST_CASE("Double DQN learns the optimal policy of a chain whose myopic choice is wrong",
          "[dqn][nn]") {
    // States 0..5 (one-hot). Action 0 "exit": reward 0.2, terminal. Action 1 "right": reward 0,
    // to s+1; at s = 5 reward 1, terminal. gamma = 0.9:
    // Q*(s, right) = 0.9^(5-s) > 0.2 = Q*(s, exit).
    const int N = 6;
    const float gamma = 0.9f;
    Rng rng(11);
    Mlp net({N, 32, 32, 2}, 0.01f);
    net.init(rng);
    AdamConfig cfg;
    cfg.lr = 3e-3f;
    DoubleDqn learner(net, cfg, 10);
    Batch b;
    const int B = 32;
    b.s = Mat::Zero(N, B);
    b.s2 = Mat::Zero(N, B);
    b.a.resize(B);
    b.r.resize(B);
    b.disc.resize(B);
    for (int u = 0; u < 3000; ++u) {
        b.s.setZero();
        b.s2.setZero();
        for (int j = 0; j < B; ++j) {
            const int s = static_cast<int>(rng.below(N));
            const int a = static_cast<int>(rng.below(2));
            b.s(s, j) = 1;
            b.a[static_cast<std::size_t>(j)] = a;
            if (a == 0) {
                b.r[static_cast<std::size_t>(j)] = 0.2f;
                b.disc[static_cast<std::size_t>(j)] = 0;
            } else if (s == N - 1) {
                b.r[static_cast<std::size_t>(j)] = 1.0f;
                b.disc[static_cast<std::size_t>(j)] = 0;
            } else {
                b.r[static_cast<std::size_t>(j)] = 0;
                b.disc[static_cast<std::size_t>(j)] = gamma;
                b.s2(s + 1, j) = 1;
            }
        }
        learner.update(b);
    }
    for (int s = 0; s < N; ++s) {
        Vec x = Vec::Zero(N);
        x(s) = 1;
        const Vec q = learner.policy().forward1(x);
        INFO("state " << s << " Q = " << q.transpose());
        CHECK(q(1) > q(0));
        CHECK(q(1) == Approx(std::pow(0.9, N - 1 - s)).margin(0.05));
        CHECK(q(0) == Approx(0.2).margin(0.05));
    }
}

TEST_CASE("the demonstrations' margin loss makes the shown action lead by the margin (DQfD)",
          "[dqn][nn]") {
    // One state, the shown action 3 with reward 0 and no bootstrap: the Huber loss pulls
    // Q(s, 3) to 0 and never sees the other actions; the margin loss pushes them below it.
    const int N = 4, A = 6;
    for (const float margin : {0.0f, 0.5f}) {
        Rng rng(5);
        Mlp net({N, 16, A}, 0.01f);
        net.init(rng);
        AdamConfig cfg;
        cfg.lr = 3e-3f;
        DoubleDqn learner(net, cfg, 10);
        Batch b;
        const int B = 8;
        b.s = Mat::Constant(N, B, 0.5f);
        b.s2 = Mat::Zero(N, B);
        b.a.assign(B, 3);
        b.r.assign(B, 0.0f);
        b.disc.assign(B, 0.0f);
        b.demo.assign(B, 1);
        b.margin = margin;
        // Start from a network that prefers action 0 by far.
        learner.policy().b(1)(0) = 2.0f;
        for (int u = 0; u < 600; ++u) learner.update(b);
        const Vec q = learner.policy().forward1(Vec::Constant(N, 0.5f));
        float other = -1e9f;
        for (int a = 0; a < A; ++a)
            if (a != 3) other = std::max(other, q(a));
        INFO("margin " << margin << ": Q = " << q.transpose());
        CHECK(q(3) == Approx(0.0).margin(0.05));
        if (margin > 0)
            CHECK(q(3) - other >= 0.9f * margin);
        else
            CHECK(other > q(3));  // nothing teaches the other actions: action 0 stays ahead
    }
}

TEST_CASE("save then load gives bit-identical outputs", "[dqn][model]") {
    const Model m = small_model(4, 3);
    const std::string bytes = serialize(m);
    Model back = deserialize(bytes, "test");
    REQUIRE(back.net.sizes() == m.net.sizes());
    REQUIRE(std::memcmp(back.net.theta().data(), m.net.theta().data(),
                        sizeof(float) * m.net.theta().size()) == 0);
    Mlp a = m.net;
    Rng rng(5);
    for (int t = 0; t < 20; ++t) {
        Vec x(16);
        for (int i = 0; i < 16; ++i) x(i) = static_cast<float>(rng.normal());
        const Vec ya = a.forward1(x);
        const Vec yb = back.net.forward1(x);
        REQUIRE(std::memcmp(ya.data(), yb.data(), sizeof(float) * ya.size()) == 0);
    }
    CHECK(serialize(back) == bytes);
}

TEST_CASE("a corrupt, truncated or mismatched model is refused", "[dqn][model]") {
    const std::string bytes = serialize(small_model(4, 3));
    SECTION("flipped byte in the weights") {
        std::string bad = bytes;
        bad[bad.size() / 2] ^= 0x10;
        CHECK_THROWS_WITH(deserialize(bad, "m"), Catch::Contains("checksum"));
    }
    SECTION("truncated") {
        CHECK_THROWS_WITH(deserialize(bytes.substr(0, bytes.size() - 100), "m"),
                          Catch::Contains("m:"));
        CHECK_THROWS(deserialize(bytes.substr(0, 10), "m"));
    }
    SECTION("not a model") {
        CHECK_THROWS_WITH(deserialize("hello world, not a model file", "m"),
                          Catch::Contains("magic"));
    }
    SECTION("layer shapes that do not fit k") {
        Model m = small_model(4, 3);
        m.header.insert_or_assign("k", std::string(1, '5'));
        CHECK_THROWS_WITH(deserialize(serialize(m), "m"), Catch::Contains("do not fit k=5"));
    }
    SECTION("another state definition") {
        Model m = small_model(4, 3);
        m.header.insert_or_assign("state", std::string("something-else"));
        CHECK_THROWS_WITH(deserialize(serialize(m), "m"), Catch::Contains("state definition"));
    }
}

TEST_CASE("forward_many gives, state by state, the bits of forward1", "[dqn][nn]") {
    // Layer widths below, at and above 128 inputs (Eigen's matrix-vector kernel sums those in
    // blocks of 16), output counts that are not a multiple of a SIMD packet, batches of 1..37.
    const std::vector<std::vector<int>> shapes = {
        {16, 128, 64, 32, 32, 10}, {7, 5, 3}, {13, 200, 130, 9}, {40, 127, 128, 129, 6}};
    Rng rng(11);
    for (const auto& sizes : shapes) {
        Mlp net(sizes, 0.01f);
        net.init(rng);
        Mlp single = net;
        for (int B : {1, 2, 3, 4, 8, 16, 37}) {
            Mat X = random_mat(rng, sizes.front(), B);
            // Values of the Fig. 7 state's kind too: exact zeros, -2, small ratios.
            for (int s = 0; s < B; s += 2) {
                X(0, s) = 0.0f;
                X(sizes.front() - 1, s) = -2.0f;
            }
            const Mat q = net.forward_many(X);
            REQUIRE(q.rows() == sizes.back());
            REQUIRE(q.cols() == B);
            for (int s = 0; s < B; ++s) {
                const Vec y = single.forward1(X.col(s));
                INFO("shape " << sizes.size() << " layers, B = " << B << ", state " << s);
                REQUIRE(std::memcmp(y.data(), q.col(s).data(), sizeof(float) * y.size()) == 0);
            }
        }
    }
}
