// HDBSCAN: from the MST to labels (dendrogram, condensed tree, stability, excess-of-mass and
// epsilon selection, labelling), following scikit-learn-contrib/hdbscan's definitions step by
// step (reference/labels-dufomap-hdbscan.md §4.1). The geometric part is in
// mutual_reachability_mst.cpp.
#include "teflow/cluster/hdbscan.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numeric>

#include "mutual_reachability_mst.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/parallel.hpp"

namespace teflow {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Link {  // one merge of the single-linkage dendrogram (scipy layout)
  int64_t left, right;
  double distance;
  int64_t size;
};

struct CondensedRow {
  int64_t parent, child;  ///< cluster ids start at n (the root); child < n is a point
  double lambda;
  int64_t child_size;
};

std::vector<Link> SingleLinkage(const std::vector<detail::MstEdge>& sorted_edges, int64_t n) {
  std::vector<int64_t> parent(static_cast<std::size_t>(2 * n - 1)),
      size(static_cast<std::size_t>(2 * n - 1), 1);
  std::iota(parent.begin(), parent.end(), int64_t{0});
  auto find = [&](int64_t x) {
    int64_t root = x;
    while (parent[root] != root) root = parent[root];
    while (parent[x] != root) x = std::exchange(parent[x], root);
    return root;
  };
  std::vector<Link> links;
  links.reserve(sorted_edges.size());
  for (std::size_t k = 0; k < sorted_edges.size(); ++k) {
    const int64_t a = find(sorted_edges[k].a), b = find(sorted_edges[k].b);
    const int64_t merged = n + static_cast<int64_t>(k);
    links.push_back({a, b, sorted_edges[k].weight, size[a] + size[b]});
    parent[a] = parent[b] = merged;
    size[merged] = size[a] + size[b];
  }
  return links;
}

// contrib's condense_tree: breadth-first from the root; a split counts only if both sides have at
// least m points, otherwise the small side's points fall out at this λ.
std::vector<CondensedRow> CondenseTree(const std::vector<Link>& links, int64_t n, int64_t m) {
  std::vector<CondensedRow> rows;
  const int64_t root = 2 * n - 2;
  std::vector<int64_t> relabel(static_cast<std::size_t>(root + 1), -1);
  relabel[root] = n;
  int64_t next_label = n + 1;
  auto size_of = [&](int64_t node) { return node < n ? int64_t{1} : links[node - n].size; };
  auto fall_out = [&](int64_t subtree, int64_t cluster, double lambda) {
    std::vector<int64_t> stack{subtree};
    while (!stack.empty()) {
      const int64_t x = stack.back();
      stack.pop_back();
      if (x < n) {
        rows.push_back({cluster, x, lambda, 1});
      } else {
        stack.push_back(links[x - n].right);
        stack.push_back(links[x - n].left);
      }
    }
  };
  std::deque<int64_t> queue{root};
  while (!queue.empty()) {
    const int64_t node = queue.front();
    queue.pop_front();
    const Link& link = links[node - n];
    const double lambda = link.distance > 0.0 ? 1.0 / link.distance : kInf;
    const int64_t left = link.left, right = link.right;
    const int64_t left_count = size_of(left), right_count = size_of(right);
    const int64_t cluster = relabel[node];
    if (left_count >= m && right_count >= m) {
      relabel[left] = next_label++;
      rows.push_back({cluster, relabel[left], lambda, left_count});
      relabel[right] = next_label++;
      rows.push_back({cluster, relabel[right], lambda, right_count});
      queue.push_back(left);
      queue.push_back(right);
    } else if (left_count < m && right_count < m) {
      fall_out(left, cluster, lambda);
      fall_out(right, cluster, lambda);
    } else if (left_count < m) {
      relabel[right] = cluster;
      fall_out(left, cluster, lambda);
      queue.push_back(right);
    } else {
      relabel[left] = cluster;
      fall_out(right, cluster, lambda);
      queue.push_back(left);
    }
  }
  // Point children of the same parent: the reference emits them in breadth-first order of the
  // fallen subtree; the order of rows changes no result below.
  return rows;
}

}  // namespace

HdbscanResult Hdbscan(const torch::Tensor& points, const HdbscanOptions& options) {
  if (!points.defined() || points.dim() != 2 || points.size(1) != 3) {
    throw ShapeError("HDBSCAN: points must be [N, 3], got " +
                     (points.defined() ? c10::str(points.sizes()) : std::string("undefined")));
  }
  if (options.min_cluster_size() < 2) throw ConfigError("HDBSCAN: min_cluster_size must be >= 2");
  if (!(options.alpha() > 0)) throw ConfigError("HDBSCAN: alpha must be > 0");
  const torch::Tensor p = points.detach().to(torch::kCPU, torch::kFloat64).contiguous();
  const int64_t n = p.size(0);
  const double* xyz = p.data_ptr<double>();
  for (int64_t i = 0; i < n * 3; ++i) {
    if (!std::isfinite(xyz[i]))
      throw ShapeError("HDBSCAN: point " + std::to_string(i / 3) + " is not finite");
  }
  const int threads = WorkerCount(options.threads());
  const int64_t m = options.min_cluster_size();
  const int64_t k = options.min_samples() > 0 ? options.min_samples() : m;

  HdbscanResult result;
  result.labels = torch::full({n}, -1, torch::kInt64);
  result.mst = torch::empty({0, 3}, torch::kFloat64);
  result.core_distance = torch::zeros({n}, torch::kFloat64);
  if (n < 2) return result;

  const std::vector<double> core = detail::CoreDistances(xyz, n, k, threads);
  std::vector<detail::MstEdge> edges =
      detail::MutualReachabilityMst(xyz, n, core, options.alpha(), threads);
  std::stable_sort(
      edges.begin(), edges.end(), [](const detail::MstEdge& a, const detail::MstEdge& b) {
        return a.weight < b.weight;
      });
  result.core_distance =
      torch::from_blob(const_cast<double*>(core.data()), {n}, torch::kFloat64).clone();
  result.mst = torch::empty({static_cast<int64_t>(edges.size()), 3}, torch::kFloat64);
  {
    auto acc = result.mst.accessor<double, 2>();
    for (std::size_t e = 0; e < edges.size(); ++e) {
      acc[static_cast<int64_t>(e)][0] = static_cast<double>(edges[e].a);
      acc[static_cast<int64_t>(e)][1] = static_cast<double>(edges[e].b);
      acc[static_cast<int64_t>(e)][2] = edges[e].weight;
    }
  }

  const std::vector<CondensedRow> rows = CondenseTree(SingleLinkage(edges, n), n, m);
  int64_t max_cluster = n;
  for (const CondensedRow& r : rows)
    max_cluster = std::max(max_cluster, r.child >= n ? r.child : r.parent);
  const auto clusters = static_cast<std::size_t>(max_cluster - n + 1);  // index c - n
  // Births, stability (contrib compute_stability), the cluster tree and each cluster's parent.
  std::vector<double> birth(clusters, 0.0), stability(clusters, 0.0);
  std::vector<int64_t> parent_of(clusters, -1);
  std::vector<std::vector<int64_t>> children(clusters);
  for (const CondensedRow& r : rows) {
    if (r.child >= n) {
      birth[static_cast<std::size_t>(r.child - n)] = r.lambda;
      parent_of[static_cast<std::size_t>(r.child - n)] = r.parent;
      children[static_cast<std::size_t>(r.parent - n)].push_back(r.child);
    }
  }
  for (const CondensedRow& r : rows) {
    const auto c = static_cast<std::size_t>(r.parent - n);
    stability[c] += (r.lambda - birth[c]) * static_cast<double>(r.child_size);
  }
  // Excess of mass, leaves first (descending ids), the root excluded.
  std::vector<char> selected(clusters, 0);
  for (std::size_t c = 1; c < clusters; ++c) selected[c] = 1;
  auto deselect_below = [&](int64_t cluster) {
    std::vector<int64_t> stack(children[static_cast<std::size_t>(cluster - n)]);
    while (!stack.empty()) {
      const int64_t x = stack.back();
      stack.pop_back();
      selected[static_cast<std::size_t>(x - n)] = 0;
      for (const int64_t y : children[static_cast<std::size_t>(x - n)]) stack.push_back(y);
    }
  };
  for (std::size_t c = clusters - 1; c >= 1; --c) {
    double subtree = 0.0;
    for (const int64_t child : children[c])
      subtree += stability[static_cast<std::size_t>(child - n)];
    if (subtree > stability[c]) {
      selected[c] = 0;
      stability[c] = subtree;
    } else {
      deselect_below(static_cast<int64_t>(c) + n);
    }
  }
  // Epsilon selection (contrib epsilon_search / traverse_upwards), leaves in ascending id order.
  const double eps = options.cluster_selection_epsilon();
  if (eps > 0.0 && clusters > 1) {
    std::vector<char> chosen(clusters, 0), processed(clusters, 0);
    for (std::size_t c = 1; c < clusters; ++c) {
      if (!selected[c]) continue;
      if (1.0 / birth[c] < eps) {
        if (processed[c]) continue;
        int64_t node = static_cast<int64_t>(c) + n;
        while (true) {  // first ancestor born above eps; a child of the root stops the climb
          const int64_t up = parent_of[static_cast<std::size_t>(node - n)];
          if (up == n) break;
          node = up;
          if (1.0 / birth[static_cast<std::size_t>(node - n)] > eps) break;
        }
        chosen[static_cast<std::size_t>(node - n)] = 1;
        std::vector<int64_t> stack(children[static_cast<std::size_t>(node - n)]);
        while (!stack.empty()) {
          const int64_t x = stack.back();
          stack.pop_back();
          processed[static_cast<std::size_t>(x - n)] = 1;
          for (const int64_t y : children[static_cast<std::size_t>(x - n)]) stack.push_back(y);
        }
      } else {
        chosen[c] = 1;
      }
    }
    selected = chosen;
  }
  // Labels: the nearest selected ancestor-or-self of each point's parent cluster; ids ascending.
  std::vector<int64_t> label_of(clusters, -1), nearest_selected(clusters, -1);
  int64_t next = 0;
  for (std::size_t c = 0; c < clusters; ++c)
    if (selected[c]) label_of[c] = next++;
  for (std::size_t c = 0; c < clusters; ++c) {  // parents have smaller ids than their children
    nearest_selected[c] =
        selected[c] ? static_cast<int64_t>(c)
                    : (c == 0 ? -1 : nearest_selected[static_cast<std::size_t>(parent_of[c] - n)]);
  }
  int64_t* labels = result.labels.data_ptr<int64_t>();
  for (const CondensedRow& r : rows) {
    if (r.child >= n) continue;
    const int64_t s = nearest_selected[static_cast<std::size_t>(r.parent - n)];
    labels[r.child] = s >= 0 ? label_of[static_cast<std::size_t>(s)] : -1;
  }
  result.clusters = next;
  return result;
}

}  // namespace teflow
