// KITTI odometry reader on the real frames of tests/kitti_sequence.hpp: formats, the
// camera-to-Velodyne pose conversion, and pose alignment of consecutive scans measured by
// nearest-neighbour distances.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <fstream>

#include "kitti_sequence.hpp"
#include "teflow/core/error.hpp"
#include "teflow/data/kitti.hpp"
#include "teflow/geometry/rigid.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

std::string SequenceDir() { return teflow_tests::KittiSequenceDir(); }

// Median over `queries` of the distance to the nearest point of `targets` (brute force, chunked).
double MedianNearestDistance(const torch::Tensor& queries, const torch::Tensor& targets) {
  std::vector<torch::Tensor> nearest;
  for (int64_t start = 0; start < queries.size(0); start += 250) {
    const torch::Tensor q = queries.slice(0, start, std::min(start + 250, queries.size(0)));
    nearest.push_back(std::get<0>(torch::cdist(q, targets).min(1)));
  }
  return torch::cat(nearest).median().item<double>();
}

// Above-ground points within 30 m (the sensor is 1.73 m above the road).
torch::Tensor AboveGround(const torch::Tensor& p) {
  const torch::Tensor keep =
      (p.select(1, 2) > -1.3) & (p.select(1, 0).abs() < 30) & (p.select(1, 1).abs() < 30);
  return p.index({keep});
}

TEST(Kitti, ReadsScansPosesTimesAndCalibration) {
  if (!fs::exists(SequenceDir())) GTEST_SKIP() << teflow_tests::KittiSequenceMissing();
  const KittiSequence seq(SequenceDir());
  ASSERT_EQ(seq.size(), 20);
  const Frame f0 = seq.Read(0);
  EXPECT_EQ(f0.points.size(0), 124668);  // reference/real-data.md §2.1
  EXPECT_EQ(seq.Read(19).points.size(0), 124301);
  EXPECT_EQ(f0.key, "000000");
  EXPECT_NEAR(seq.Read(5).timestamp_s, 0.5184302, 1e-7);
  EXPECT_TRUE(torch::allclose(f0.pose, torch::eye(4, torch::kFloat64), 0, 1e-6));
  EXPECT_FALSE(f0.ground_mask.defined());
  // Tr maps Velodyne x (forward) to camera z (forward).
  EXPECT_NEAR(seq.velo_to_cam()[2][0].item<double>(), 0.9999738645903, 1e-12);
  // In the Velodyne frame the car drives along +x: about 16.4 m over the 20 frames.
  const torch::Tensor last = seq.Read(19).pose;
  EXPECT_NEAR(last[0][3].item<double>(), 16.4, 0.3);
  EXPECT_LT(std::abs(last[1][3].item<double>()), 1.5);
  EXPECT_NO_THROW(CheckRigid(last, "pose 19"));
}

TEST(Kitti, ConvertedPosesAlignConsecutiveScansToAFewCentimetres) {
  if (!fs::exists(SequenceDir())) GTEST_SKIP() << teflow_tests::KittiSequenceMissing();
  torch::manual_seed(0);
  at::set_num_threads(2);
  const KittiSequence seq(SequenceDir());
  double best_aligned = 1e9, worst_aligned = 0.0, best_identity = 1e9, worst_identity = 0.0;
  for (int64_t i = 0; i + 1 < seq.size(); ++i) {
    const Frame a = seq.Read(i), b = seq.Read(i + 1);
    const torch::Tensor source = AboveGround(a.points);
    const torch::Tensor target = AboveGround(b.points);
    const torch::Tensor sample =
        source.index_select(0, torch::randperm(source.size(0)).slice(0, 0, 600));
    const double aligned =
        MedianNearestDistance(TransformPoints(sample, RelativePose(a.pose, b.pose)), target);
    const double identity = MedianNearestDistance(sample, target);
    best_aligned = std::min(best_aligned, aligned);
    worst_aligned = std::max(worst_aligned, aligned);
    best_identity = std::min(best_identity, identity);
    worst_identity = std::max(worst_identity, identity);
    EXPECT_LT(aligned, 0.08) << "pair " << i;
    EXPECT_LT(aligned, identity) << "pair " << i;
  }
  std::cout << "[ measured ] per-pair median NN distance, 19 pairs: converted poses "
            << best_aligned << "-" << worst_aligned << " m, identity " << best_identity << "-"
            << worst_identity << " m\n";
}

TEST(Kitti, BadFoldersAndFilesNameWhatIsWrong) {
  const fs::path dir = fs::temp_directory_path() / ("teflow_kitti_bad_" + std::to_string(getpid()));
  fs::create_directories(dir / "velodyne");
  try {
    KittiSequence{dir.string()};
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("velodyne/ has no .bin scan"), std::string::npos)
        << e.what();
  }
  std::ofstream(dir / "velodyne" / "000000.bin", std::ios::binary)
      << std::string(20, '\0');  // 1.25 points
  std::ofstream(dir / "calib.txt") << "P0: 1 2 3\n";
  try {
    KittiSequence{dir.string()};
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("calib.txt: no 'Tr:' line"), std::string::npos)
        << e.what();
  }
  std::ofstream(dir / "calib.txt") << "Tr: 1 0 0 0 0 1 0 0 0 0 1 x\n";
  try {
    KittiSequence{dir.string()};
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("calib.txt:1: 'x' is not a finite number"),
              std::string::npos)
        << e.what();
  }
  std::ofstream(dir / "calib.txt") << "Tr: 1 0 0 0 0 1 0 0 0 0 1 0\n";
  std::ofstream(dir / "poses.txt") << "1 0 0 0 0 1 0 0 0 0 1 0\n";
  const KittiSequence seq(dir.string());
  try {
    seq.Read(0);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("20 bytes is not a whole number of points"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace teflow
