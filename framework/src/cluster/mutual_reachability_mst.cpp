#include "mutual_reachability_mst.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "teflow/core/parallel.hpp"

namespace teflow::detail {
namespace {

constexpr int kLeafSize = 16;
constexpr double kInf = std::numeric_limits<double>::infinity();

class BoxTree {
 public:
  struct Node {
    double lo[3], hi[3];
    int32_t left = -1, right = -1;  ///< children; -1 for a leaf
    int32_t begin = 0, end = 0;     ///< rows [begin, end) of `order`
    double min_core = 0.0;
    int64_t component = -1;  ///< the component of all its points, or -1 when mixed
  };

  BoxTree(const double* xyz, int64_t n) : xyz_(xyz), order_(static_cast<std::size_t>(n)) {
    std::iota(order_.begin(), order_.end(), int64_t{0});
    nodes_.reserve(static_cast<std::size_t>(2 * n / kLeafSize + 2));
    if (n > 0) Build(0, static_cast<int32_t>(n));
  }

  const std::vector<Node>& nodes() const { return nodes_; }
  const std::vector<int64_t>& order() const { return order_; }
  const double* point(int64_t i) const { return xyz_ + i * 3; }

  static double BoxDist2(const Node& node, const double* q) {
    double s = 0.0;
    for (int d = 0; d < 3; ++d) {
      const double v =
          q[d] < node.lo[d] ? node.lo[d] - q[d] : (q[d] > node.hi[d] ? q[d] - node.hi[d] : 0.0);
      s += v * v;
    }
    return s;
  }
  static double Dist2(const double* a, const double* b) {
    const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return dx * dx + dy * dy + dz * dz;
  }

  /// Sets every node's smallest core distance (bottom-up: children follow their parent).
  void SetCores(const std::vector<double>& core) {
    for (auto it = nodes_.rbegin(); it != nodes_.rend(); ++it) {
      if (it->left < 0) {
        it->min_core = kInf;
        for (int32_t r = it->begin; r < it->end; ++r)
          it->min_core = std::min(it->min_core, core[order_[r]]);
      } else {
        it->min_core = std::min(nodes_[it->left].min_core, nodes_[it->right].min_core);
      }
    }
  }
  /// Sets every node's single component (or -1), from the per-point components.
  void SetComponents(const std::vector<int64_t>& component) {
    for (auto it = nodes_.rbegin(); it != nodes_.rend(); ++it) {
      if (it->left < 0) {
        it->component = component[order_[it->begin]];
        for (int32_t r = it->begin + 1; r < it->end && it->component >= 0; ++r)
          if (component[order_[r]] != it->component) it->component = -1;
      } else {
        const int64_t l = nodes_[it->left].component, r = nodes_[it->right].component;
        it->component = l == r ? l : -1;
      }
    }
  }

 private:
  int32_t Build(int32_t begin, int32_t end) {
    const auto id = static_cast<int32_t>(nodes_.size());
    nodes_.emplace_back();
    Node node;
    node.begin = begin;
    node.end = end;
    for (int d = 0; d < 3; ++d) node.lo[d] = kInf, node.hi[d] = -kInf;
    for (int32_t r = begin; r < end; ++r) {
      const double* p = point(order_[r]);
      for (int d = 0; d < 3; ++d)
        node.lo[d] = std::min(node.lo[d], p[d]), node.hi[d] = std::max(node.hi[d], p[d]);
    }
    if (end - begin > kLeafSize) {
      int dim = 0;
      for (int d = 1; d < 3; ++d)
        if (node.hi[d] - node.lo[d] > node.hi[dim] - node.lo[dim]) dim = d;
      const int32_t mid = begin + (end - begin) / 2;
      std::nth_element(order_.begin() + begin,
                       order_.begin() + mid,
                       order_.begin() + end,
                       [&](int64_t a, int64_t b) { return point(a)[dim] < point(b)[dim]; });
      node.left = Build(begin, mid);
      node.right = Build(mid, end);
    }
    nodes_[static_cast<std::size_t>(id)] = node;
    return id;
  }

  const double* xyz_;
  std::vector<int64_t> order_;
  std::vector<Node> nodes_;
};

// The k smallest squared distances from q (insertion into a sorted array; k is small).
void KnnSearch(const BoxTree& tree, int32_t id, const double* q, int k, double* best) {
  const BoxTree::Node& node = tree.nodes()[static_cast<std::size_t>(id)];
  if (BoxTree::BoxDist2(node, q) > best[k - 1]) return;
  if (node.left < 0) {
    for (int32_t r = node.begin; r < node.end; ++r) {
      const double d = BoxTree::Dist2(q, tree.point(tree.order()[r]));
      if (d >= best[k - 1]) continue;
      int j = k - 1;
      for (; j > 0 && best[j - 1] > d; --j) best[j] = best[j - 1];
      best[j] = d;
    }
    return;
  }
  const auto& l = tree.nodes()[static_cast<std::size_t>(node.left)];
  const auto& r = tree.nodes()[static_cast<std::size_t>(node.right)];
  const bool left_first = BoxTree::BoxDist2(l, q) <= BoxTree::BoxDist2(r, q);
  KnnSearch(tree, left_first ? node.left : node.right, q, k, best);
  KnnSearch(tree, left_first ? node.right : node.left, q, k, best);
}

struct Candidate {
  double weight = kInf;
  int64_t to = -1;
};

// Nearest point of another component under the mutual-reachability distance.
void OtherComponentSearch(const BoxTree& tree,
                          int32_t id,
                          const double* q,
                          double core_q,
                          int64_t component,
                          const std::vector<double>& core,
                          const std::vector<int64_t>& components,
                          double alpha,
                          Candidate& best) {
  const BoxTree::Node& node = tree.nodes()[static_cast<std::size_t>(id)];
  if (node.component == component) return;
  const double bound =
      std::max({core_q, node.min_core, std::sqrt(BoxTree::BoxDist2(node, q)) / alpha});
  if (bound >= best.weight) return;
  if (node.left < 0) {
    for (int32_t r = node.begin; r < node.end; ++r) {
      const int64_t j = tree.order()[r];
      if (components[j] == component || std::max(core_q, core[j]) >= best.weight) continue;
      const double w =
          std::max({core_q, core[j], std::sqrt(BoxTree::Dist2(q, tree.point(j))) / alpha});
      if (w < best.weight) best = {w, j};
    }
    return;
  }
  const auto& l = tree.nodes()[static_cast<std::size_t>(node.left)];
  const auto& r = tree.nodes()[static_cast<std::size_t>(node.right)];
  const bool left_first = BoxTree::BoxDist2(l, q) <= BoxTree::BoxDist2(r, q);
  OtherComponentSearch(tree,
                       left_first ? node.left : node.right,
                       q,
                       core_q,
                       component,
                       core,
                       components,
                       alpha,
                       best);
  OtherComponentSearch(tree,
                       left_first ? node.right : node.left,
                       q,
                       core_q,
                       component,
                       core,
                       components,
                       alpha,
                       best);
}

int64_t Find(std::vector<int64_t>& parent, int64_t x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace

std::vector<double> CoreDistances(const double* xyz, int64_t n, int64_t k, int threads) {
  std::vector<double> core(static_cast<std::size_t>(std::max<int64_t>(n, 0)), 0.0);
  k = std::min(k, n - 1);
  if (n <= 1 || k <= 0) return core;
  const BoxTree tree(xyz, n);
  const int kk = static_cast<int>(k + 1);  // the point itself comes first
  ParallelBlocks(n, threads, 256, [&](int, int64_t begin, int64_t end) {
    std::vector<double> best(static_cast<std::size_t>(kk));
    for (int64_t i = begin; i < end; ++i) {
      std::fill(best.begin(), best.end(), kInf);
      KnnSearch(tree, 0, xyz + i * 3, kk, best.data());
      core[static_cast<std::size_t>(i)] = std::sqrt(best[static_cast<std::size_t>(kk - 1)]);
    }
  });
  return core;
}

std::vector<MstEdge> MutualReachabilityMst(
    const double* xyz, int64_t n, const std::vector<double>& core, double alpha, int threads) {
  std::vector<MstEdge> edges;
  if (n <= 1) return edges;
  edges.reserve(static_cast<std::size_t>(n - 1));
  BoxTree tree(xyz, n);
  tree.SetCores(core);
  std::vector<int64_t> parent(static_cast<std::size_t>(n)), component(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), int64_t{0});
  std::vector<Candidate> cached(static_cast<std::size_t>(n));
  std::vector<Candidate> component_best(static_cast<std::size_t>(n));
  std::vector<int64_t> component_from(static_cast<std::size_t>(n));
  while (static_cast<int64_t>(edges.size()) < n - 1) {
    for (int64_t i = 0; i < n; ++i) component[i] = Find(parent, i);
    tree.SetComponents(component);
    ParallelBlocks(n, threads, 256, [&](int, int64_t begin, int64_t end) {
      for (int64_t i = begin; i < end; ++i) {
        Candidate& c = cached[static_cast<std::size_t>(i)];
        if (c.to >= 0 && component[c.to] != component[i])
          continue;  // still the nearest eligible point
        c = Candidate{};
        OtherComponentSearch(
            tree, 0, xyz + i * 3, core[i], component[i], core, component, alpha, c);
      }
    });
    std::fill(component_best.begin(), component_best.end(), Candidate{});
    for (int64_t i = 0; i < n; ++i) {
      const Candidate& c = cached[static_cast<std::size_t>(i)];
      Candidate& best = component_best[static_cast<std::size_t>(component[i])];
      if (c.to >= 0 && c.weight < best.weight) {
        best = c;
        component_from[static_cast<std::size_t>(component[i])] = i;
      }
    }
    const std::size_t before = edges.size();
    for (int64_t c = 0; c < n; ++c) {
      const Candidate& best = component_best[static_cast<std::size_t>(c)];
      if (best.to < 0) continue;
      const int64_t a = component_from[static_cast<std::size_t>(c)];
      const int64_t ra = Find(parent, a), rb = Find(parent, best.to);
      if (ra == rb) continue;  // the other component chose the same (or an equal-weight) edge
      parent[std::max(ra, rb)] = std::min(ra, rb);
      edges.push_back({a, best.to, best.weight});
    }
    if (edges.size() == before) break;  // cannot happen for finite points; guards an endless loop
  }
  return edges;
}

}  // namespace teflow::detail
