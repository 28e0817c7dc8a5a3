// segmenter/hdbscan — per-frame HDBSCAN clusters, OpenSceneFlow's process.py labels
// (reference/labels-dufomap-hdbscan.md §5):
//   input: dynamic     → "dufocluster": HDBSCAN of the points with dufo == 1 (needs "dufo");
//   input: non_ground  → "cluster":     HDBSCAN of the non-ground points (the reference uses
//   alpha 1.1).
// Stored labels are HDBSCAN's + 1: 0 = not an input point or noise, k >= 1 = cluster k, int16.
// A frame with fewer than `min_points` input points gets all zeros (the reference's guard for
// frames with too few dynamic points). The clustering itself is teflow::Hdbscan (exact mode).
#include <torch/torch.h>

#include <string>
#include <vector>

#include "teflow/api/segmenter.hpp"
#include "teflow/cluster/hdbscan.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/options.hpp"
#include "teflow/core/plugin_abi.hpp"

namespace teflow::plugins {

/// What is clustered: DUFOMap's dynamic points, or every non-ground point.
enum class HdbscanInput { kDynamic, kNonGround };
TEFLOW_ENUM_NAMES(HdbscanInput,
                  {HdbscanInput::kDynamic, "dynamic"},
                  {HdbscanInput::kNonGround, "non_ground"})

// The clustering options are teflow::HdbscanOptions' own (one definition, one documentation);
// `threads` 0 takes the label stage's thread count.
struct HdbscanSegmenterOptions : HdbscanOptions {
  TEFLOW_ARG(HdbscanInput, input) = HdbscanInput::kDynamic;
  TEFLOW_ARG(int64_t, min_points) = 20;
  HdbscanSegmenterOptions() { cluster_selection_epsilon(0.7); }  // the reference's label setting
  template <class V>
  void Visit(V& v) {
    TEFLOW_ENUM(
        v,
        input,
        "dynamic: cluster dufo points into 'dufocluster'; non_ground: all non-ground points "
        "into 'cluster'");
    HdbscanOptions::Visit(v);
    TEFLOW_FIELD(v, min_points, "frames with fewer input points get no clusters");
  }
  void Validate(OptionsCheck& c) const {
    HdbscanOptions::Validate(c);
    TEFLOW_REQUIRE(c, min_points_ >= 0, min_points, "min_points >= 0");
  }
};

class HdbscanSegmenter final : public Segmenter {
 public:
  using Options = HdbscanSegmenterOptions;
  explicit HdbscanSegmenter(const Options& options) : options_(options) {}

  std::vector<std::string> Consumes() const override {
    return options_.input() == HdbscanInput::kDynamic ? std::vector<std::string>{"dufo"}
                                                      : std::vector<std::string>{};
  }
  std::vector<std::string> Produces() const override {
    return {options_.input() == HdbscanInput::kDynamic ? "dufocluster" : "cluster"};
  }

  void Label(const Scene& scene, SceneLabels& labels, const SegmenterContext& context) override {
    HdbscanOptions h = options_;
    if (h.threads() == 0) h.threads(context.threads);
    const std::string out_key = Produces().front();
    for (int64_t i = 0; i < scene.size(); ++i) {
      const Frame f = scene.Read(i);
      torch::Tensor mask;
      if (options_.input() == HdbscanInput::kDynamic) {
        mask = labels.At(i, "dufo").to(torch::kBool);
      } else {
        mask = f.ground_mask.defined() ? ~f.ground_mask.to(torch::kBool)
                                       : torch::ones({f.size()}, torch::kBool);
      }
      if (mask.size(0) != f.size()) {
        throw DataError("segmenter/hdbscan: scene " + scene.name() + ", frame " + f.key +
                        ": the input mask has " + std::to_string(mask.size(0)) + " entries for " +
                        std::to_string(f.size()) + " points");
      }
      torch::Tensor out = torch::zeros({f.size()}, torch::kInt16);
      const torch::Tensor rows = mask.nonzero().squeeze(1);
      if (rows.size(0) >= options_.min_points() && rows.size(0) > 0) {
        const HdbscanResult r = Hdbscan(f.points.index_select(0, rows), h);
        out.index_put_({rows}, (r.labels + 1).to(torch::kInt16));
      }
      labels.frames[static_cast<std::size_t>(i)][out_key] = out;
      if (context.progress) context.progress(i + 1, scene.size());
    }
  }

 private:
  Options options_;
};

}  // namespace teflow::plugins

TEFLOW_PLUGIN(
    teflow::plugins::HdbscanSegmenter,
    teflow::Segmenter,
    "hdbscan",
    "HDBSCAN clusters per frame: dynamic points -> dufocluster, or non-ground points -> cluster");
