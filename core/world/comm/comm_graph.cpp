// core/world/comm/comm_graph.cpp — communication graph on Boost.Graph.
#include "core/world/comm/comm_graph.hpp"

#include <algorithm>
#include <cstdlib>
#include <numeric>

#include <boost/graph/connected_components.hpp>

namespace seqalloc::comm {

void CommGraph::rebuild(std::span<const int> positions, int reach,
                        std::span<const std::uint8_t> absent) {
    const bool same_size =
        positions.size() == positions_.size() && offset_.size() == positions.size() + 1;
    positions_.assign(positions.begin(), positions.end());
    reach_ = reach;
    const auto n = positions_.size();
    absent_count_ = 0;
    if (!absent.empty()) {
        absent_.assign(n, 0);
        for (std::size_t v = 0; v < n && v < absent.size(); ++v)
            if (absent[v]) {
                absent_[v] = 1;
                ++absent_count_;
            }
    }
    // Sweep in position order: each robot links to those ahead within reach, so the cost is
    // O(n log n + edges) rather than all pairs. An absent robot links to none (and none to it).
    rear_to_front(positions_, order_);
    scratch_.clear();
    for (std::size_t a = 0; a < n; ++a) {
        const int u = order_[a];
        if (absent_count_ > 0 && absent_[static_cast<std::size_t>(u)]) continue;
        for (std::size_t b = a + 1; b < n; ++b) {
            const int v = order_[b];
            if (positions_[static_cast<std::size_t>(v)] - positions_[static_cast<std::size_t>(u)] >
                reach)
                break;
            if (absent_count_ > 0 && absent_[static_cast<std::size_t>(v)]) continue;
            scratch_.emplace_back(std::min(u, v), std::max(u, v));
        }
    }
    std::sort(scratch_.begin(), scratch_.end());
    // Robots mostly work in place between rounds: the same links give the same adjacency.
    if (same_size && scratch_ == edges_) return;
    edges_.swap(scratch_);
    // Adjacency from the sorted links: vertex x meets its links (a, x), a < x, before its
    // links (x, b), each group ascending, so every neighbour list comes out ascending.
    offset_.assign(n + 1, 0);
    for (auto [u, v] : edges_) {
        ++offset_[static_cast<std::size_t>(u) + 1];
        ++offset_[static_cast<std::size_t>(v) + 1];
    }
    for (std::size_t i = 0; i < n; ++i) offset_[i + 1] += offset_[i];
    adj_.resize(edges_.size() * 2);
    order_.assign(offset_.begin(), offset_.end() - 1);  // fill cursor per vertex
    for (auto [u, v] : edges_) {
        adj_[static_cast<std::size_t>(order_[static_cast<std::size_t>(u)]++)] = v;
        adj_[static_cast<std::size_t>(order_[static_cast<std::size_t>(v)]++)] = u;
    }
}

bool CommGraph::linked(int a, int b) const noexcept {
    if (a == b || a < 0 || b < 0 || a >= size() || b >= size()) return false;
    if (absent(a) || absent(b)) return false;
    return std::abs(position(a) - position(b)) <= reach_;
}

std::vector<int> CommGraph::neighbors(int v) const {
    const std::span<const int> nb = neighbours(v);
    return std::vector<int>(nb.begin(), nb.end());
}

// Breadth-first search over the ascending neighbour lists: a vertex's parent is the first
// discovered vertex next to it, so ties go to the lower id, as in Boost.Graph's
// breadth_first_search over the same adjacency.
void CommGraph::bfs(int from) const {
    const auto n = positions_.size();
    parent_.assign(n, -1);
    depth_.assign(n, -1);
    queue_.clear();
    depth_[static_cast<std::size_t>(from)] = 0;
    queue_.push_back(from);
    for (std::size_t head = 0; head < queue_.size(); ++head) {
        const int u = queue_[head];
        for (int v : neighbours(u)) {
            const auto vi = static_cast<std::size_t>(v);
            if (depth_[vi] >= 0) continue;
            parent_[vi] = u;
            depth_[vi] = depth_[static_cast<std::size_t>(u)] + 1;
            queue_.push_back(v);
        }
    }
}

bool CommGraph::route(int from, int to, std::vector<int>& path) const {
    path.clear();
    if (from < 0 || to < 0 || from >= size() || to >= size()) return false;
    if (from == to) {
        path.push_back(from);
        return true;
    }
    bfs(from);
    if (depth_[static_cast<std::size_t>(to)] < 0) return false;
    for (int v = to; v != -1; v = parent_[static_cast<std::size_t>(v)]) path.push_back(v);
    std::reverse(path.begin(), path.end());
    return true;
}

std::vector<int> CommGraph::route(int from, int to) const {
    std::vector<int> path;
    route(from, to, path);
    return path;
}

std::vector<int> CommGraph::hops_from(int from) const {
    if (from < 0 || from >= size()) return std::vector<int>(static_cast<std::size_t>(size()), -1);
    bfs(from);
    return depth_;
}

CommGraph::Graph CommGraph::boost_graph() const {
    Graph g(positions_.size());
    for (auto [u, v] : edges_)
        boost::add_edge(static_cast<std::size_t>(u), static_cast<std::size_t>(v), g);
    return g;
}

std::vector<int> CommGraph::components() const {
    std::vector<int> comp(static_cast<std::size_t>(size()), 0);
    if (comp.empty()) return comp;
    boost::connected_components(boost_graph(), comp.data());
    if (absent_count_ == 0) return comp;
    // Absent vertices are isolated: drop their labels and renumber the others, still in
    // order of their lowest vertex.
    std::vector<int> relabel(comp.size(), -1);
    int next = 0;
    for (std::size_t v = 0; v < comp.size(); ++v) {
        if (absent_[v]) {
            comp[v] = -1;
            continue;
        }
        int& l = relabel[static_cast<std::size_t>(comp[v])];
        if (l < 0) l = next++;
        comp[v] = l;
    }
    return comp;
}

int CommGraph::component_count() const {
    const auto c = components();
    return c.empty() ? 0 : std::max(0, *std::max_element(c.begin(), c.end()) + 1);
}

std::vector<int> positions_of(std::span<const RobotView> robots, bool committed) {
    std::vector<int> x(robots.size());
    for (const RobotView& r : robots)
        x[static_cast<std::size_t>(r.id)] = committed ? r.hop_target : r.position;
    return x;
}

void rear_to_front(std::span<const int> positions, std::vector<int>& order) {
    order.resize(positions.size());
    std::iota(order.begin(), order.end(), 0);
    sort_rear_to_front(order,
                       [positions](int r) { return positions[static_cast<std::size_t>(r)]; });
}

std::vector<int> rear_to_front(std::span<const int> positions) {
    std::vector<int> order;
    rear_to_front(positions, order);
    return order;
}

}  // namespace seqalloc::comm
