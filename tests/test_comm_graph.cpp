// tests/test_comm_graph.cpp — communication graph: links, fewest-hop routes, components.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <vector>

#include "core/world/comm/comm_graph.hpp"
#include "seqalloc/random.hpp"

using namespace seqalloc;
using namespace seqalloc::comm;
using V = std::vector<int>;

TEST_CASE("Links join robots within reach; components split at a gap", "[comm][graph]") {
    CommGraph g(V{0, 3, 5, 12}, 4);
    CHECK(g.size() == 4);
    CHECK(g.linked(0, 1));
    CHECK(g.linked(1, 2));
    CHECK_FALSE(g.linked(0, 2));  // 5 segments
    CHECK_FALSE(g.linked(2, 3));  // 7 segments
    CHECK(g.edges() == 2);
    CHECK(g.neighbors(1) == V{0, 2});
    CHECK(g.components() == V{0, 0, 0, 1});
    CHECK(g.component_count() == 2);
    CHECK_FALSE(g.connected());
    CHECK(g.route(0, 2) == V{0, 1, 2});
    CHECK(g.route(2, 0) == V{2, 1, 0});
    CHECK(g.route(0, 3).empty());
    CHECK(g.route(3, 3) == V{3});
    CHECK(g.hops_from(0) == V{0, 1, 2, -1});
}

TEST_CASE("Exactly reach apart is linked (the kernel's gap rule)", "[comm][graph]") {
    CommGraph g(V{0, 4, 8}, 4);
    CHECK(g.connected());
    CHECK(g.linked(0, 1));
    CHECK_FALSE(g.linked(0, 2));
    g.rebuild(V{0, 5}, 4);  // rebuild reuses the object
    CHECK_FALSE(g.connected());
}

TEST_CASE("Routes take the fewest hops, whatever the id order", "[comm][graph]") {
    // ids out of position order: 1@0, 4@2, 2@4, 3@6, 0@8
    CommGraph g(V{8, 0, 4, 6, 2}, 4);
    CHECK(g.connected());
    CHECK(g.route(1, 0) == V{1, 2, 0});  // 0 → 4 → 8: the only two-hop path
    CHECK(g.hops_from(1) == V{2, 0, 1, 2, 1});
    CHECK(rear_to_front(V{8, 0, 4, 6, 2}) == V{1, 4, 2, 3, 0});
}

TEST_CASE("Robots on one segment form a clique; ties in order go by id", "[comm][graph]") {
    CommGraph g(V{3, 3, 3, 3, 3}, 1);
    CHECK(g.edges() == 10);
    CHECK(g.degree(2) == 4);
    CHECK(g.route(0, 4) == V{0, 4});
    CHECK(rear_to_front(V{5, 3, 3, 1}) == V{3, 1, 2, 0});
}

TEST_CASE("positions_of reads the kernel's robot views", "[comm][graph]") {
    std::vector<RobotView> rv(3);
    for (int i = 0; i < 3; ++i) {
        rv[static_cast<std::size_t>(i)].id = i;
        rv[static_cast<std::size_t>(i)].position = 2 * i;
        rv[static_cast<std::size_t>(i)].hop_target = 2 * i + (i == 1);
    }
    CHECK(positions_of(rv) == V{0, 3, 4});
    CHECK(positions_of(rv, false) == V{0, 2, 4});
}

TEST_CASE("Large line: components and hop counts", "[comm][graph]") {
    V pos;
    for (int i = 0; i < 200; ++i) pos.push_back(i * 3 + (i >= 100 ? 10 : 0));  // gap after 99
    CommGraph g(pos, 4);
    const V c = g.components();
    CHECK(c[0] == 0);
    CHECK(c[99] == 0);
    CHECK(c[100] == 1);
    CHECK(g.component_count() == 2);
    CHECK(g.hops_from(0)[99] == 99);
    CHECK(g.route(100, 199).size() == 100);
}

TEST_CASE("Neighbour lists are ascending and survive rebuilds; routes reuse their vector",
          "[comm][graph]") {
    Rng rng(17);
    CommGraph g;
    std::vector<int> path;
    for (int trial = 0; trial < 200; ++trial) {
        const int n = 1 + static_cast<int>(rng.below(30));
        V pos(static_cast<std::size_t>(n));
        for (int& x : pos) x = static_cast<int>(rng.below(40));
        const int reach = 1 + static_cast<int>(rng.below(5));
        g.rebuild(pos, reach);
        std::size_t ends = 0;
        for (int v = 0; v < n; ++v) {
            V expect;
            for (int u = 0; u < n; ++u)
                if (u != v && std::abs(pos[static_cast<std::size_t>(u)] -
                                       pos[static_cast<std::size_t>(v)]) <= reach)
                    expect.push_back(u);
            const auto nb = g.neighbours(v);
            CHECK(V(nb.begin(), nb.end()) == expect);  // every link, ascending
            CHECK(g.neighbors(v) == expect);
            CHECK(g.degree(v) == static_cast<int>(expect.size()));
            ends += expect.size();
        }
        CHECK(g.edges() * 2 == ends);
        const int a = static_cast<int>(rng.below(static_cast<std::uint64_t>(n)));
        const int b = static_cast<int>(rng.below(static_cast<std::uint64_t>(n)));
        const bool found = g.route(a, b, path);
        CHECK(path == g.route(a, b));
        CHECK(found == !path.empty());
        const V hops = g.hops_from(a);
        CHECK(found == (hops[static_cast<std::size_t>(b)] >= 0));
        if (found) CHECK(static_cast<int>(path.size()) == hops[static_cast<std::size_t>(b)] + 1);
        const V comp = g.components();
        CHECK(found == (comp[static_cast<std::size_t>(a)] == comp[static_cast<std::size_t>(b)]));
    }
}
