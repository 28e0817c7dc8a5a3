// hdbscan_parity — compare teflow's HDBSCAN with reference labels computed elsewhere.
//
//   build/bin/hdbscan_parity DIR
//
// DIR holds point sets `points_<name>.bin` (little-endian float64, N × 3, no header) and reference
// labels `labels_<mode>_<name>.bin` (little-endian int32, N), e.g. from
// scikit-learn-contrib/hdbscan in its exact mode (algorithm='prims_kdtree') with min_cluster_size
// 20 and cluster_selection_epsilon 0.7 (the OpenSceneFlow settings). For every label file it runs
// teflow's HDBSCAN with the parameters its name implies (mode "exact"/"default"/"generic": alpha 1,
// ε 0.7; "exact_alpha1.1": alpha 1.1; "exact_eps0": ε 0; "generic_ms5": min_samples 5, ε 0; the
// blob set: ε 0) and prints N, time, cluster counts, noise fractions and the adjusted Rand index.
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "teflow/cluster/agreement.hpp"
#include "teflow/cluster/hdbscan.hpp"

namespace fs = std::filesystem;

namespace {

template <class T>
std::vector<T> ReadRaw(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<T> out(bytes.size() / sizeof(T));
  std::memcpy(out.data(), bytes.data(), out.size() * sizeof(T));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: hdbscan_parity DIR (see the header of bench/hdbscan_parity.cpp)\n";
    return 2;
  }
  at::set_num_threads(2);
  std::vector<fs::path> label_files;
  for (const auto& e : fs::directory_iterator(argv[1]))
    if (e.path().filename().string().rfind("labels_", 0) == 0) label_files.push_back(e.path());
  std::sort(label_files.begin(), label_files.end());
  std::printf("%-34s %7s %9s %9s %9s %8s %8s %8s\n",
              "reference labels",
              "N",
              "time_s",
              "clusters",
              "ref_clust",
              "noise",
              "ref_noise",
              "ARI");
  for (const fs::path& file : label_files) {
    const std::string stem = file.stem().string().substr(7);  // <mode>_<name>
    std::string name;
    for (const char* set : {"kitti_5k",
                            "kitti_10k",
                            "kitti_20k",
                            "kitti_40k",
                            "synth_dynamic",
                            "synth_nonground_10k",
                            "blobs"}) {
      const std::string s(set);
      if (stem.size() > s.size() && stem.compare(stem.size() - s.size(), s.size(), s) == 0)
        name = s;
    }
    if (name.empty()) continue;
    const std::string mode = stem.substr(0, stem.size() - name.size() - 1);
    const std::vector<double> xyz =
        ReadRaw<double>(fs::path(argv[1]) / ("points_" + name + ".bin"));
    const std::vector<int32_t> ref = ReadRaw<int32_t>(file);
    const auto n = static_cast<int64_t>(xyz.size() / 3);
    teflow::HdbscanOptions options;
    options.min_cluster_size(20).cluster_selection_epsilon(
        name == "blobs" || mode == "exact_eps0" ? 0.0 : 0.7);
    if (mode == "exact_alpha1.1") options.alpha(1.1);
    if (mode == "generic_ms5") options.min_samples(5);
    const torch::Tensor points =
        torch::from_blob(const_cast<double*>(xyz.data()), {n, 3}, torch::kFloat64);
    const auto start = std::chrono::steady_clock::now();
    const teflow::HdbscanResult r = teflow::Hdbscan(points, options);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const torch::Tensor reference =
        torch::from_blob(const_cast<int32_t*>(ref.data()), {n}, torch::kInt32).to(torch::kInt64);
    const int64_t ref_clusters = reference.max().item<int64_t>() + 1;
    std::printf("%-34s %7lld %9.3f %9lld %9lld %8.4f %8.4f %8.5f\n",
                file.filename().string().c_str(),
                static_cast<long long>(n),
                seconds,
                static_cast<long long>(r.clusters),
                static_cast<long long>(ref_clusters),
                (r.labels < 0).to(torch::kDouble).mean().item<double>(),
                (reference < 0).to(torch::kDouble).mean().item<double>(),
                teflow::AdjustedRandIndex(r.labels, reference));
  }
  return 0;
}
