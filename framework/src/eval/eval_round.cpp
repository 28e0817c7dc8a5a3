#include "eval_round.hpp"

#include <algorithm>

#include "teflow/dist/process_group.hpp"

namespace teflow {

torch::Tensor RoundShare::PredictionOf(int r) const {
  if (!Predicted(r)) return torch::Tensor();
  const auto k = static_cast<std::size_t>(r);
  return all.narrow(0, offset[k], rows[k]);
}

RoundShare ShareRound(ProcessGroup& group, const RoundEntry& mine) {
  const int world = group.world_size(), rank = group.rank();
  // Per rank: rows of its prediction (-1: none), seconds, iterations.
  torch::Tensor stats = torch::zeros({3, world}, torch::kFloat64);
  if (mine.has_frame) {
    stats[0][rank] =
        mine.prediction.defined() ? static_cast<double>(mine.prediction.size(0)) : -1.0;
    stats[1][rank] = mine.seconds;
    stats[2][rank] = static_cast<double>(mine.iterations);
  }
  std::vector<torch::Tensor> exchange{stats};
  group.AllReduceSum(exchange);
  RoundShare share;
  const auto got = exchange[0].accessor<double, 2>();
  share.offset.assign(static_cast<std::size_t>(world) + 1, 0);
  for (int r = 0; r < world; ++r) {
    share.rows.push_back(static_cast<int64_t>(got[0][r]));
    share.seconds.push_back(got[1][r]);
    share.iterations.push_back(static_cast<int64_t>(got[2][r]));
    share.offset[r + 1] = share.offset[r] + std::max<int64_t>(0, share.rows.back());
  }
  share.all = torch::zeros({share.offset.back(), 3}, torch::kFloat32);
  if (mine.prediction.defined())
    share.all.narrow(0, share.offset[rank], mine.prediction.size(0)).copy_(mine.prediction);
  if (share.offset.back() > 0) {
    std::vector<torch::Tensor> predictions{share.all};
    group.AllReduceSum(predictions);
    share.all = predictions[0];
  }
  return share;
}

}  // namespace teflow
