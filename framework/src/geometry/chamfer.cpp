#include "teflow/geometry/chamfer.hpp"

#include <torch/torch.h>

#include <limits>
#include <memory>

#include "teflow/core/error.hpp"
#include "teflow/core/parallel.hpp"
#include "teflow/geometry/device_nearest.hpp"

namespace teflow {

ChamferTerms TruncatedChamfer(const torch::Tensor& a,
                              const torch::Tensor& b,
                              double truncate,
                              int threads) {
  for (const auto* t : {&a, &b}) {
    if (!t->defined() || t->dim() != 2 || t->size(1) != 3 || t->size(0) == 0) {
      throw ShapeError("chamfer: point sets must be non-empty [N, 3], got " +
                       (t->defined() ? c10::str(t->sizes()) : std::string("undefined")));
    }
  }
  if (a.scalar_type() != b.scalar_type())
    throw ShapeError("chamfer: both point sets need the same dtype");
  ChamferTerms out;
  torch::Tensor found0, found1;  // only with τ > 0: a nearest neighbour within τ
  {
    torch::NoGradGuard no_grad;
    if (UsesTorchSearch(SearchPath::kAuto, a)) {  // LibTorch operations (a GPU's tensors)
      out.index0 = (truncate > 0 ? TorchNearestWithin(a, b, truncate) : TorchNearest(a, b, 1))
                       .index.squeeze(1);
      out.index1 = (truncate > 0 ? TorchNearestWithin(b, a, truncate) : TorchNearest(b, a, 1))
                       .index.squeeze(1);
    } else {  // k-d trees: the two built at once, one per core, then each searched on all cores
      std::unique_ptr<KdTree> tree_of_a, tree_of_b;
      ParallelBlocks(2, WorkerCount(threads), 1, [&](int, int64_t begin, int64_t end) {
        for (int64_t i = begin; i < end; ++i)
          (i == 0 ? tree_of_b : tree_of_a) =
              std::make_unique<KdTree>(i == 0 ? b : a, KnnBackend::kCompact, 0, 1);
      });
      // Bounded searches with τ > 0: pairs beyond τ never enter the loss. Each cloud's points
      // are searched in its own tree's leaf order (spatially coherent, no sort of the queries).
      const auto search = [&](const KdTree& tree, const torch::Tensor& queries, const KdTree& own) {
        const torch::Tensor order = own.LeafOrder();
        return (truncate > 0 ? tree.NearestWithin(queries, truncate, threads, order)
                             : tree.Query(queries, 1, threads, order))
            .index.squeeze(1);
      };
      out.index0 = search(*tree_of_b, a, *tree_of_a);
      out.index1 = search(*tree_of_a, b, *tree_of_b);
    }
    if (truncate > 0) {
      found0 = out.index0 >= 0;
      found1 = out.index1 >= 0;
    }
  }
  const auto distances = [](const torch::Tensor& from,
                            const torch::Tensor& to,
                            const torch::Tensor& index,
                            const torch::Tensor& found) {
    if (!found.defined()) return (from - to.index_select(0, index.to(from.device()))).pow(2).sum(1);
    const torch::Tensor d =
        (from - to.index_select(0, index.clamp_min(0).to(from.device()))).pow(2).sum(1);
    return torch::where(found.to(from.device()),
                        d,
                        torch::full({}, std::numeric_limits<double>::infinity(), d.options()));
  };
  out.dist0 = distances(a, b, out.index0, found0);
  out.dist1 = distances(b, a, out.index1, found1);
  out.index0 = out.index0.to(a.device());
  out.index1 = out.index1.to(a.device());
  if (truncate > 0) {
    const torch::Tensor keep0 = out.dist0.detach() <= truncate,
                        keep1 = out.dist1.detach() <= truncate;
    out.loss =
        out.dist0.index({keep0}).mean() + out.dist1.index({keep1}).mean();  // NaN when none is kept
  } else {
    out.loss = out.dist0.mean() + out.dist1.mean();
  }
  return out;
}

}  // namespace teflow
