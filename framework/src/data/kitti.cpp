#include "teflow/data/kitti.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "teflow/core/error.hpp"
#include "teflow/geometry/rigid.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

// 12 numbers of a 3x4 row-major matrix -> [4, 4] float64.
torch::Tensor Matrix3x4(const std::vector<double>& v) {
  torch::Tensor m = torch::eye(4, torch::kFloat64);
  auto a = m.accessor<double, 2>();
  for (int i = 0; i < 12; ++i) a[i / 4][i % 4] = v[static_cast<std::size_t>(i)];
  return m;
}

std::vector<double> ParseNumbers(const std::string& text, const std::string& where) {
  std::vector<double> values;
  std::istringstream in(text);
  std::string token;
  while (in >> token) {
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(v)) {
      throw DataError(where + ": '" + token + "' is not a finite number");
    }
    values.push_back(v);
  }
  return values;
}

std::ifstream Open(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw DataError("KITTI sequence: cannot read " + path.string() + " (missing file?)");
  return in;
}

}  // namespace

KittiSequence::KittiSequence(std::string folder) : folder_(std::move(folder)) {
  const fs::path root(folder_);
  const fs::path velodyne = root / "velodyne";
  std::error_code ec;
  if (!fs::is_directory(velodyne, ec)) {
    throw DataError("KITTI sequence " + folder_ + ": no velodyne/ folder with NNNNNN.bin scans");
  }
  for (const auto& entry : fs::directory_iterator(velodyne, ec))
    if (entry.path().extension() == ".bin") scans_.push_back(entry.path().string());
  std::sort(scans_.begin(), scans_.end());
  if (scans_.empty()) throw DataError("KITTI sequence " + folder_ + ": velodyne/ has no .bin scan");

  // Calibration: the "Tr:" line (Velodyne -> camera 0).
  {
    const fs::path calib = root / "calib.txt";
    std::ifstream in = Open(calib);
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      if (line.rfind("Tr:", 0) != 0) continue;
      const std::string where = calib.string() + ":" + std::to_string(number);
      const auto v = ParseNumbers(line.substr(3), where);
      if (v.size() != 12)
        throw DataError(where + ": Tr needs 12 numbers, got " + std::to_string(v.size()));
      velo_to_cam_ = Matrix3x4(v);
    }
    if (!velo_to_cam_.defined())
      throw DataError(calib.string() + ": no 'Tr:' line (Velodyne -> camera 0)");
  }
  const torch::Tensor cam_to_velo = RigidInverse(velo_to_cam_);

  // Poses (camera 0) -> Velodyne frame: Tr⁻¹ · P_i · Tr.
  {
    const fs::path poses = root / "poses.txt";
    std::ifstream in = Open(poses);
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      const std::string where = poses.string() + ":" + std::to_string(number);
      const auto v = ParseNumbers(line, where);
      if (v.size() != 12)
        throw DataError(where + ": a pose needs 12 numbers, got " + std::to_string(v.size()));
      poses_.push_back(cam_to_velo.matmul(Matrix3x4(v)).matmul(velo_to_cam_));
    }
  }
  if (poses_.size() < scans_.size()) {
    throw DataError("KITTI sequence " + folder_ + ": poses.txt has " +
                    std::to_string(poses_.size()) + " poses for " + std::to_string(scans_.size()) +
                    " scans");
  }
  // Times are optional (10 Hz assumed without them).
  const fs::path times = root / "times.txt";
  if (fs::exists(times, ec)) {
    std::ifstream in = Open(times);
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      const auto v = ParseNumbers(line, times.string() + ":" + std::to_string(number));
      if (!v.empty()) times_.push_back(v[0]);
    }
  }
}

KittiSequence::~KittiSequence() = default;

std::string KittiSequence::name() const { return fs::path(folder_).filename().string(); }

std::string KittiSequence::FrameKey(int64_t index) const {
  return fs::path(scans_.at(static_cast<std::size_t>(index))).stem().string();
}

Frame KittiSequence::Read(int64_t index) const {
  if (index < 0 || index >= size()) {
    throw DataError("KITTI sequence " + folder_ + ": frame " + std::to_string(index) +
                    " out of range [0, " + std::to_string(size()) + ")");
  }
  const std::string& file = scans_[static_cast<std::size_t>(index)];
  std::ifstream in(file, std::ios::binary);
  if (!in) throw DataError(file + ": cannot read scan");
  in.seekg(0, std::ios::end);
  const std::streamoff bytes = in.tellg();
  in.seekg(0);
  if (bytes % 16 != 0) {
    throw DataError(file + ": " + std::to_string(bytes) +
                    " bytes is not a whole number of points (16 bytes each: x, y, z, reflectance); "
                    "the file is truncated or not a KITTI scan");
  }
  torch::Tensor raw = torch::empty({bytes / 16, 4}, torch::kFloat32);
  in.read(reinterpret_cast<char*>(raw.data_ptr<float>()), bytes);
  if (!in) throw DataError(file + ": read failed");

  Frame frame;
  frame.scene = name();
  frame.key = FrameKey(index);
  frame.timestamp_s = static_cast<std::size_t>(index) < times_.size()
                          ? times_[static_cast<std::size_t>(index)]
                          : 0.1 * static_cast<double>(index);
  frame.points = raw.index({torch::indexing::Slice(), torch::indexing::Slice(0, 3)}).contiguous();
  frame.pose = poses_[static_cast<std::size_t>(index)].clone();
  return frame;
}

}  // namespace teflow
