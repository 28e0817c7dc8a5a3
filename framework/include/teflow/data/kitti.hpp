// teflow/data/kitti.hpp — a KITTI odometry sequence as a Scene.
//
// Folder layout (the native KITTI one): velodyne/NNNNNN.bin (N x 4 float32 little-endian: x, y, z,
// reflectance; Velodyne frame, x forward, y left, z up), poses.txt (per frame a 3x4 row-major
// camera-0 pose P_i in the camera-0 frame of frame 0), calib.txt (line "Tr:" = Velodyne -> camera
// 0, 3x4), times.txt (seconds). Frame poses are converted to the Velodyne frame:
//   P_velo,i = Tr⁻¹ · P_i · Tr      (so RelativePose(P_velo,i, P_velo,i+1) maps scan i into scan
//   i+1)
// KITTI has no ground mask, ground truth or labels: those tensors stay undefined.
#pragma once

#include <torch/types.h>

#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/data/scene.hpp"

namespace teflow {

class TEFLOW_API KittiSequence final : public Scene {
 public:
  /// Reads poses, calibration and times now (scans lazily). Throws DataError for a missing or
  /// malformed file, naming the file and line.
  explicit KittiSequence(std::string folder);
  ~KittiSequence() override;

  std::string name() const override;
  int64_t size() const override { return static_cast<int64_t>(scans_.size()); }
  Frame Read(int64_t index) const override;
  std::string FrameKey(int64_t index) const override;  ///< the scan's file stem, without reading it

  /// Velodyne -> camera-0 calibration Tr, [4, 4] float64.
  const torch::Tensor& velo_to_cam() const { return velo_to_cam_; }

 private:
  std::string folder_;
  std::vector<std::string> scans_;
  std::vector<torch::Tensor> poses_;  // Velodyne-frame poses, [4, 4] float64
  std::vector<double> times_;
  torch::Tensor velo_to_cam_;
};

}  // namespace teflow
