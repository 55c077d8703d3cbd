// core/world/comm/comm_graph.hpp — the communication graph: robots are vertices, a link joins
// two robots within l_wc (k segments); shortest-hop routes and connected components.
//
// Links are kept as a compressed adjacency (every vertex's neighbours ascending, the order
// a Boost.Graph adjacency_list built from the sorted links has), so `rebuild` allocates
// nothing in the steady state and routes are a breadth-first search over reused scratch.
// components() runs Boost.Graph's connected_components on a graph built on demand.
// Rebuild it from positions whenever robots move: `rebuild` reuses storage. The const
// queries use the graph's own scratch: one graph is for one thread at a time.
//
//   CommGraph g;
//   g.rebuild(std::vector<int>{0, 3, 5, 12}, /*reach=*/4);   // segments, k
//   g.connected();                // false: 5 → 12 is 7 > 4 segments
//   g.route(0, 2);                // {0, 1, 2}: fewest hops
//   g.components();               // {0, 0, 0, 1}
//
// Absent robots (failed ones, docs/protocols.md "Robot failures"): `rebuild(x, k, absent)`
// with absent[v] != 0 leaves vertex v without links: it neither sends, receives nor relays.
// It keeps its id (so per-robot arrays stay indexed by robot id); components() labels it -1
// and connected() asks only whether the present robots are connected.
#pragma once
#include <algorithm>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <boost/graph/adjacency_list.hpp>

#include "seqalloc/observation.hpp"

namespace seqalloc::comm {

class CommGraph {
public:
    using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::undirectedS>;

    CommGraph() = default;
    CommGraph(std::span<const int> positions, int reach,
              std::span<const std::uint8_t> absent = {}) {
        rebuild(positions, reach, absent);
    }

    // Link i–j iff |x_i − x_j| ≤ reach (positions and reach in segments) and neither is
    // absent. `absent`: per robot id, nonzero = absent; empty = every robot present.
    void rebuild(std::span<const int> positions, int reach,
                 std::span<const std::uint8_t> absent = {});

    int size() const noexcept { return static_cast<int>(positions_.size()); }
    int reach() const noexcept { return reach_; }
    int position(int v) const noexcept { return positions_[static_cast<std::size_t>(v)]; }
    // Some robot is absent (rebuild's `absent` had a nonzero entry).
    bool any_absent() const noexcept { return absent_count_ > 0; }
    int absent_count() const noexcept { return absent_count_; }
    bool absent(int v) const noexcept {
        return absent_count_ > 0 && absent_[static_cast<std::size_t>(v)] != 0;
    }
    // Per robot id (size() entries, nonzero = absent); empty when none is absent.
    std::span<const std::uint8_t> absent_mask() const noexcept {
        return absent_count_ > 0 ? std::span<const std::uint8_t>(absent_)
                                 : std::span<const std::uint8_t>{};
    }
    bool linked(int a, int b) const noexcept;
    std::vector<int> neighbors(int v) const;
    // The same without a copy: valid until the next rebuild.
    std::span<const int> neighbours(int v) const noexcept {
        const auto i = static_cast<std::size_t>(v);
        return std::span<const int>(adj_).subspan(
            static_cast<std::size_t>(offset_[i]),
            static_cast<std::size_t>(offset_[i + 1] - offset_[i]));
    }
    int degree(int v) const noexcept {
        const auto i = static_cast<std::size_t>(v);
        return offset_[i + 1] - offset_[i];
    }
    std::size_t edges() const noexcept { return edges_.size(); }

    // Vertices from `from` to `to` inclusive along a fewest-hop path (BFS; ties broken by
    // the lower vertex id, so routes are reproducible); empty when unreachable.
    std::vector<int> route(int from, int to) const;
    // The same into `path` (its storage reused); false (path empty) when unreachable.
    bool route(int from, int to, std::vector<int>& path) const;
    // Hop distance from `from` to every vertex, -1 when unreachable.
    std::vector<int> hops_from(int from) const;

    // Component label per vertex (0-based, labels in order of the lowest vertex); -1 for an
    // absent vertex (it is in no component).
    std::vector<int> components() const;
    int component_count() const;  // components of the present vertices
    bool connected() const { return size() - absent_count_ <= 1 || component_count() == 1; }

private:
    void bfs(int from) const;  // parent_ and depth_ from `from`
    Graph boost_graph() const;

    std::vector<int> positions_;
    int reach_ = 0;
    std::vector<std::uint8_t> absent_;  // per vertex when absent_count_ > 0 (else not read)
    int absent_count_ = 0;
    std::vector<std::pair<int, int>> edges_;           // the links, sorted
    std::vector<int> offset_{0};                       // vertex v's neighbours: adj_[offset_[v] ..
    std::vector<int> adj_;                             //   offset_[v + 1]), ascending
    mutable std::vector<int> parent_, depth_, queue_;  // bfs scratch
    std::vector<std::pair<int, int>> scratch_;         // rebuild's new links (storage reused)
    std::vector<int> order_;                           // rebuild's rear-to-front order (reused)
};

// Positions of the kernel's robots by id. `committed` = true takes hop_target (where a
// robot mid-hop will stand, the kernel's connectivity view); false takes position.
std::vector<int> positions_of(std::span<const RobotView> robots, bool committed = true);

// Sorts robot ids rear to front: by position_of(id), ties by id. The decision order of
// Fig. 3, used by the kernel's ideal rounds and by the protocols' chains.
template <class PositionOf>
void sort_rear_to_front(std::span<int> ids, PositionOf position_of) {
    std::sort(ids.begin(), ids.end(), [&position_of](int a, int b) {
        const int pa = position_of(a), pb = position_of(b);
        return pa != pb ? pa < pb : a < b;
    });
}

// Every robot id (0 .. positions.size() - 1), sorted rear to front by `positions`.
std::vector<int> rear_to_front(std::span<const int> positions);
// The same into `order` (its storage reused).
void rear_to_front(std::span<const int> positions, std::vector<int>& order);

}  // namespace seqalloc::comm
