// events/comm/comm_graph.cpp — communication graph on Boost.Graph.
#include "events/comm/comm_graph.hpp"

#include <algorithm>
#include <cstdlib>
#include <numeric>

#include <boost/graph/breadth_first_search.hpp>
#include <boost/graph/connected_components.hpp>

namespace seqalloc::comm {

void CommGraph::rebuild(std::span<const int> positions, int reach) {
    const bool same_size = positions.size() == positions_.size() && built_;
    positions_.assign(positions.begin(), positions.end());
    reach_ = reach;
    const auto n = positions_.size();
    // Sweep in position order: each robot links to those ahead within reach, so the cost is
    // O(n log n + edges) rather than all pairs. Edges are added in (lower id, higher id)
    // order of a fixed sort, so adjacency order (and BFS tie-breaks) is reproducible.
    rear_to_front(positions_, order_);
    scratch_.clear();
    for (std::size_t a = 0; a < n; ++a) {
        const int u = order_[a];
        for (std::size_t b = a + 1; b < n; ++b) {
            const int v = order_[b];
            if (positions_[static_cast<std::size_t>(v)] - positions_[static_cast<std::size_t>(u)] >
                reach)
                break;
            scratch_.emplace_back(std::min(u, v), std::max(u, v));
        }
    }
    std::sort(scratch_.begin(), scratch_.end());
    // Robots mostly work in place between rounds: the same links give the same graph, built
    // in the same order, so the Boost graph (a list node per edge) is kept as it is.
    if (same_size && scratch_ == edges_) return;
    edges_.swap(scratch_);
    g_ = Graph(n);
    for (auto [u, v] : edges_)
        boost::add_edge(static_cast<std::size_t>(u), static_cast<std::size_t>(v), g_);
    built_ = true;
}

bool CommGraph::linked(int a, int b) const noexcept {
    if (a == b || a < 0 || b < 0 || a >= size() || b >= size()) return false;
    return std::abs(position(a) - position(b)) <= reach_;
}

std::vector<int> CommGraph::neighbors(int v) const {
    std::vector<int> out;
    for (auto [it, end] = boost::adjacent_vertices(static_cast<std::size_t>(v), g_); it != end;
         ++it)
        out.push_back(static_cast<int>(*it));
    std::sort(out.begin(), out.end());
    return out;
}

int CommGraph::degree(int v) const noexcept {
    return static_cast<int>(boost::degree(static_cast<std::size_t>(v), g_));
}

namespace {

// Records each vertex's BFS parent and depth as it is discovered.
struct Recorder : boost::default_bfs_visitor {
    std::vector<int>* parent;
    std::vector<int>* depth;
    template <class E, class G>
    void tree_edge(E e, const G& g) const {
        const auto s = boost::source(e, g), t = boost::target(e, g);
        (*parent)[t] = static_cast<int>(s);
        (*depth)[t] = (*depth)[s] + 1;
    }
};

void bfs(const CommGraph::Graph& g, int from, std::vector<int>& parent, std::vector<int>& depth) {
    const auto n = boost::num_vertices(g);
    parent.assign(n, -1);
    depth.assign(n, -1);
    depth[static_cast<std::size_t>(from)] = 0;
    std::vector<boost::default_color_type> color(n);
    Recorder vis;
    vis.parent = &parent;
    vis.depth = &depth;
    boost::breadth_first_search(g, static_cast<std::size_t>(from),
                                boost::visitor(vis).color_map(boost::make_iterator_property_map(
                                    color.begin(), boost::get(boost::vertex_index, g))));
}

}  // namespace

std::vector<int> CommGraph::route(int from, int to) const {
    if (from < 0 || to < 0 || from >= size() || to >= size()) return {};
    if (from == to) return {from};
    std::vector<int> parent, depth;
    bfs(g_, from, parent, depth);
    if (depth[static_cast<std::size_t>(to)] < 0) return {};
    std::vector<int> path;
    for (int v = to; v != -1; v = parent[static_cast<std::size_t>(v)]) path.push_back(v);
    std::reverse(path.begin(), path.end());
    return path;
}

std::vector<int> CommGraph::hops_from(int from) const {
    std::vector<int> parent, depth;
    if (from < 0 || from >= size()) return std::vector<int>(static_cast<std::size_t>(size()), -1);
    bfs(g_, from, parent, depth);
    return depth;
}

std::vector<int> CommGraph::components() const {
    std::vector<int> comp(static_cast<std::size_t>(size()), 0);
    if (comp.empty()) return comp;
    boost::connected_components(g_, comp.data());
    return comp;
}

int CommGraph::component_count() const {
    const auto c = components();
    return c.empty() ? 0 : *std::max_element(c.begin(), c.end()) + 1;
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
