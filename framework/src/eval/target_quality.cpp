#include "teflow/eval/target_quality.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "teflow/core/number_text.hpp"
#include "teflow/losses/window_labels.hpp"

namespace teflow {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Norm(const std::array<double, 3>& v) {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

std::array<double, 3> Difference(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}

double AngleDeg(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  const double na = Norm(a), nb = Norm(b);
  if (na == 0 || nb == 0) return 180.0;
  const double c = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (na * nb);
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI;
}

double Median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double Mean(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double Ratio(double a, double b) { return b > 0 ? a / b : kNaN; }

std::string Vector(const std::array<double, 3>& v) {
  return "[" + JsonNumber(v[0]) + ", " + JsonNumber(v[1]) + ", " + JsonNumber(v[2]) + "]";
}

}  // namespace

TargetQualityAccumulator::TargetQualityAccumulator(TargetQualityOptions options)
    : options_(options) {}

void TargetQualityAccumulator::Add(const Window& w,
                                   const std::vector<ClusterSupervision>& records) {
  ++q_.windows;
  if (!HasGroundTruth(w)) return;
  ++q_.windows_with_truth;
  const torch::Tensor gt = w.gt_flow.to(torch::kCPU, torch::kFloat64);
  const torch::Tensor valid = w.gt_valid.to(torch::kCPU, torch::kBool);
  const torch::Tensor instance = w.gt_instance.defined()
                                     ? w.gt_instance.to(torch::kCPU, torch::kInt64)
                                     : torch::zeros({gt.size(0)}, torch::kInt64);
  const torch::Tensor category =
      w.gt_category.defined() ? w.gt_category.to(torch::kCPU, torch::kInt64) : torch::Tensor();
  const torch::Tensor clustered = DynamicClusterMask(w).to(torch::kCPU);
  // Labels.
  if (w.dynamic.defined()) {
    const torch::Tensor label = w.dynamic.to(torch::kCPU, torch::kBool).index({valid});
    const torch::Tensor truth = gt.index({valid}).norm(2, 1) >= options_.dynamic_threshold;
    q_.label_points += label.size(0);
    label_static_ += truth.logical_not().sum().item<double>();
    label_static_ok_ += (label.logical_not() & truth.logical_not()).sum().item<double>();
    label_dynamic_ += truth.sum().item<double>();
    label_dynamic_ok_ += (label & truth).sum().item<double>();
  }
  if (w.cluster.defined() && clustered.any().item<bool>()) {
    const torch::Tensor ids = w.cluster.to(torch::kCPU, torch::kInt64).index({clustered});
    const torch::Tensor objects = instance.index({clustered});
    for (const torch::Tensor& id : std::get<0>(at::_unique(ids)).unbind()) {
      const torch::Tensor of = objects.index({ids == id});
      const torch::Tensor counts = std::get<2>(at::_unique2(of, false, false, true));
      purity_hits_ += counts.max().item<double>();
      purity_points_ += static_cast<double>(of.size(0));
    }
  }
  // Targets.
  const torch::Tensor cluster_ids =
      w.cluster.defined() ? w.cluster.to(torch::kCPU, torch::kInt64) : torch::Tensor();
  for (const ClusterSupervision& r : records) {
    ++q_.clusters;
    if (r.winner < 0) {
      ++q_.without_target;
      continue;
    }
    if (!cluster_ids.defined()) continue;
    const torch::Tensor members = clustered & (cluster_ids == r.cluster) & valid;
    if (!members.any().item<bool>()) continue;
    ClusterTargetSample s;
    s.scene = w.scene;
    s.frame = w.frame_index;
    s.cluster = r.cluster;
    s.points = members.sum().item<int64_t>();
    const torch::Tensor g = gt.index({members}).mean(0);
    for (int a = 0; a < 3; ++a) s.truth[static_cast<std::size_t>(a)] = g[a].item<double>();
    const torch::Tensor of = instance.index({members});
    const auto [values, inverse, counts] = at::_unique2(of, true, false, true);
    s.object = values[counts.argmax()].item<int64_t>();
    if (category.defined()) {
      const auto [kinds, unused, kind_counts] =
          at::_unique2(category.index({members}), true, false, true);
      s.meta_class = Av2MetaClass(static_cast<int>(kinds[kind_counts.argmax()].item<int64_t>()));
    }
    s.has_target = true;
    s.target = r.target;
    s.error = Norm(Difference(s.target, s.truth));
    s.angle_deg = AngleDeg(s.target, s.truth);
    const double truth_norm = Norm(s.truth);
    s.magnitude_error = truth_norm > 0 ? std::abs(Norm(s.target) - truth_norm) / truth_norm : kNaN;
    s.moving = truth_norm >= options_.moving_threshold;
    q_.samples.push_back(s);
  }
}

TargetQuality TargetQualityAccumulator::Result() const {
  TargetQuality q = q_;
  std::vector<double> error, angle, magnitude, not_moving;
  int64_t over = 0;
  for (const ClusterTargetSample& s : q.samples) {
    if (!s.moving) {
      not_moving.push_back(Norm(s.target));
      continue;
    }
    error.push_back(s.error);
    angle.push_back(s.angle_deg);
    magnitude.push_back(s.magnitude_error);
    over += s.error > 1.0 ? 1 : 0;
  }
  q.moving = static_cast<int64_t>(error.size());
  q.not_moving = static_cast<int64_t>(not_moving.size());
  q.epe_median = Median(error);
  q.epe_mean = Mean(error);
  q.angle_median_deg = Median(angle);
  q.magnitude_error_median = Median(magnitude);
  q.share_over_1m =
      error.empty() ? kNaN : static_cast<double>(over) / static_cast<double>(error.size());
  q.not_moving_target_median = Median(not_moving);
  std::array<std::vector<double>, kMetaClassCount> by_class;
  for (const ClusterTargetSample& s : q.samples)
    if (s.moving && s.meta_class >= 0)
      by_class[static_cast<std::size_t>(s.meta_class)].push_back(s.error);
  for (std::size_t k = 0; k < by_class.size(); ++k) {
    q.moving_by_class[k] = static_cast<int64_t>(by_class[k].size());
    q.epe_median_by_class[k] = Median(by_class[k]);
    q.epe_mean_by_class[k] = Mean(by_class[k]);
  }
  // Frame-to-frame change of the same object (moving clusters; one sample per object and frame:
  // the object's largest cluster).
  std::map<std::pair<std::string, int64_t>, std::map<int64_t, const ClusterTargetSample*>> tracks;
  for (const ClusterTargetSample& s : q.samples) {
    if (!s.moving || s.object == 0) continue;
    const ClusterTargetSample*& slot = tracks[{s.scene, s.object}][s.frame];
    if (slot == nullptr || slot->points < s.points) slot = &s;
  }
  std::vector<double> change, truth_change;
  for (const auto& [object, frames] : tracks) {
    for (const auto& [t, s] : frames) {
      const auto next = frames.find(t + 1);
      if (next == frames.end()) continue;
      change.push_back(Norm(Difference(next->second->target, s->target)));
      truth_change.push_back(Norm(Difference(next->second->truth, s->truth)));
    }
  }
  q.f2f_pairs = static_cast<int64_t>(change.size());
  q.f2f_change = Mean(change);
  q.truth_f2f_change = Mean(truth_change);
  q.static_accuracy = Ratio(label_static_ok_, label_static_);
  q.dynamic_accuracy = Ratio(label_dynamic_ok_, label_dynamic_);
  q.cluster_purity = Ratio(purity_hits_, purity_points_);
  if (q.windows > 0 && q.windows_with_truth == 0) {
    q.note =
        "no ground truth in these scenes (no flow datasets): target and label quality cannot be "
        "measured";
  }
  return q;
}

std::map<std::string, double> TargetQuality::Values() const {
  std::map<std::string, double> values = {
      {"targets.clusters", static_cast<double>(clusters)},
      {"targets.moving", static_cast<double>(moving)},
      {"targets.without_target", static_cast<double>(without_target)},
      {"targets.not_moving", static_cast<double>(not_moving)},
      {"targets.epe_median", epe_median},
      {"targets.epe_mean", epe_mean},
      {"targets.angle_median_deg", angle_median_deg},
      {"targets.magnitude_error_median", magnitude_error_median},
      {"targets.share_over_1m", share_over_1m},
      {"targets.not_moving_target_median", not_moving_target_median},
      {"targets.f2f_change", f2f_change},
      {"targets.truth_f2f_change", truth_f2f_change},
      {"labels.static_accuracy", static_accuracy},
      {"labels.dynamic_accuracy", dynamic_accuracy},
      {"labels.cluster_purity", cluster_purity}};
  for (std::size_t k = 0; k < moving_by_class.size(); ++k) {
    const std::string key = std::string("targets.") + MetaClassKeys()[k];
    values[key + ".moving"] = static_cast<double>(moving_by_class[k]);
    values[key + ".epe_median"] = epe_median_by_class[k];
    values[key + ".epe_mean"] = epe_mean_by_class[k];
  }
  return values;
}

std::string TargetQuality::ToJson() const {
  std::ostringstream js;
  js << "{\n  \"windows\": " << windows << ", \"windows_with_truth\": " << windows_with_truth
     << ", \"f2f_pairs\": " << f2f_pairs << ", \"label_points\": " << label_points
     << ",\n  \"note\": " << JsonString(note) << ",\n  \"values\": {";
  bool first = true;
  for (const auto& [key, value] : Values()) {
    js << (first ? "" : ", ") << JsonString(key) << ": " << JsonNumber(value);
    first = false;
  }
  js << "},\n  \"clusters\": [";
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const ClusterTargetSample& s = samples[i];
    js << (i ? "," : "") << "\n    {\"scene\": " << JsonString(s.scene)
       << ", \"frame\": " << s.frame << ", \"cluster\": " << s.cluster
       << ", \"object\": " << s.object << ", \"class\": "
       << (s.meta_class >= 0 ? JsonString(MetaClassKeys()[static_cast<std::size_t>(s.meta_class)])
                             : std::string("null"))
       << ", \"points\": " << s.points << ", \"moving\": " << (s.moving ? "true" : "false")
       << ", \"target\": " << Vector(s.target) << ", \"truth\": " << Vector(s.truth)
       << ", \"error\": " << JsonNumber(s.error) << ", \"angle_deg\": " << JsonNumber(s.angle_deg)
       << "}";
  }
  js << "\n  ]\n}\n";
  return js.str();
}

// One format for the header and the lines, so the columns line up.
constexpr const char* kColumns =
    "%-9s %-7s %-10s %-11s %-11s %-9s %-13s %-17s %-12s %-20s %-10s %-7s %s";

std::string TargetQualityHeader() {
  char line[512];
  std::snprintf(line,
                sizeof line,
                kColumns,
                "clusters",
                "moving",
                "no target",
                "not moving",
                "median EPE",
                "mean EPE",
                "median angle",
                "median |mag| err",
                "> 1 m/frame",
                "f2f change (truth)",
                "labels SA",
                "DA",
                "purity");
  return line;
}

std::string TargetQualityLine(const TargetQuality& q) {
  const auto f = [](double v, const char* format) {
    if (!std::isfinite(v)) return std::string("–");
    char text[32];
    std::snprintf(text, sizeof text, format, v);
    return std::string(text);
  };
  char line[512];
  std::snprintf(line,
                sizeof line,
                kColumns,
                std::to_string(q.clusters).c_str(),
                std::to_string(q.moving).c_str(),
                std::to_string(q.without_target).c_str(),
                std::to_string(q.not_moving).c_str(),
                f(q.epe_median, "%.3f").c_str(),
                f(q.epe_mean, "%.3f").c_str(),
                f(q.angle_median_deg, "%.1f deg").c_str(),
                f(100 * q.magnitude_error_median, "%.0f %%").c_str(),
                f(100 * q.share_over_1m, "%.0f %%").c_str(),
                (f(q.f2f_change, "%.3f") + " (" + f(q.truth_f2f_change, "%.3f") + ")").c_str(),
                f(100 * q.static_accuracy, "%.1f %%").c_str(),
                f(100 * q.dynamic_accuracy, "%.1f %%").c_str(),
                f(100 * q.cluster_purity, "%.1f %%").c_str());
  return line;
}

std::string TargetQualityByClass(const TargetQuality& q) {
  std::string out;
  for (std::size_t k = 0; k < q.moving_by_class.size(); ++k) {
    if (q.moving_by_class[k] == 0) continue;
    char part[128];
    std::snprintf(part,
                  sizeof part,
                  "%s%s %lld: %.3f / %.3f",
                  out.empty() ? "" : ", ",
                  MetaClassKeys()[k],
                  static_cast<long long>(q.moving_by_class[k]),
                  q.epe_median_by_class[k],
                  q.epe_mean_by_class[k]);
    out += part;
  }
  return out.empty() ? "–" : out;
}

}  // namespace teflow
