// teflow/data/h5_scene.hpp — OpenSceneFlow's HDF5 layout: one file per scene, one group per frame
// named by its timestamp string (reference/data-and-evaluation.md §1.2).
//
//   key                    shape   dtype     Frame field
//   lidar                  (N,≥3)  float32   points (first three columns)
//   pose                   (4,4)   float32 | float64   pose (float64 in memory)
//   ground_mask            (N,)    bool | uint8        ground_mask
//   flow                   (N,3)   float32   flow (absolute, t -> t+1)
//   flow_is_valid          (N,)    bool      flow_is_valid
//   flow_category_indices  (N,)    uint8 | int8        flow_category (AV2 index)
//   flow_instance_id       (N,)    int16     instance_id
//   ego_motion             (4,4)   float32 | float64   ego_motion
//   eval_mask              (N,1) | (N,)  bool          eval_mask (always written (N,1))
//   lidar_id               (N,)    uint8 | float32     lidar_id
//   lidar_dt               (N,)    float32   lidar_dt
//   dufo                   (N,)    uint8     dynamic (0/1)
//   dufocluster            (N,)    int16     cluster
//   anything else          as stored         extra[key] (predictions: (N,3) float32 absolute flow)
//
// Booleans are HDF5 enums over int8 {FALSE = 0, TRUE = 1}, as h5py writes them. Reading records
// each key's on-disk dtype in Frame::stored_dtype so writing back reproduces every dataset exactly.
// Frames are sorted by the numeric value of their group name (the reference's order).
#pragma once

#include <torch/types.h>

#include <map>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/data/scene.hpp"

namespace teflow {

class TEFLOW_API H5Scene final : public Scene {
 public:
  /// Opens the file and lists its frame groups. Throws DataError for a missing, truncated or
  /// non-HDF5 file, or a file without frame groups.
  explicit H5Scene(std::string path);
  ~H5Scene() override;

  std::string name() const override;  ///< the file name without .h5 (the scene id)
  int64_t size() const override { return static_cast<int64_t>(keys_.size()); }
  /// Reads one group. Throws DataError naming file, group and key for a missing required key
  /// (lidar, pose), a wrong dtype or shape, or unreadable data.
  Frame Read(int64_t index) const override;
  std::string FrameKey(int64_t index) const override {
    return keys_.at(static_cast<std::size_t>(index));
  }
  /// Group names in frame order.
  const std::vector<std::string>& frame_keys() const { return keys_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<std::string> keys_;
};

/// Write `frames` as one scene file (each frame's `key` names its group), atomically: a temporary
/// file renamed into place. Undefined tensors are not written; eval_mask is written (N,1).
/// Throws DataError for frames whose tensors disagree with the layout (naming frame and key).
TEFLOW_API void WriteH5Scene(const std::string& path, const std::vector<Frame>& frames);

/// Why `path` does not open as an HDF5 file ("no such file", "not an HDF5 file ...", "cannot
/// open ... (truncated or corrupt?)": HDF5 refuses a file shorter than the end-of-file address its
/// superblock records), or "" when it opens. The label stage uses it to remake a broken sidecar.
TEFLOW_API std::string WhyH5FileDoesNotOpen(const std::string& path);

/// A label sidecar file: one group per frame key holding that frame's label datasets (OpenSceneFlow
/// keys "dufo" uint8, "dufocluster" / "cluster" int16, each [N]), written atomically.
TEFLOW_API void WriteH5Labels(const std::string& path,
                              const std::vector<std::string>& frame_keys,
                              const std::vector<std::map<std::string, torch::Tensor>>& labels);
/// Every dataset of every listed frame group of a label sidecar. Throws DataError naming the file
/// and group when one is missing.
TEFLOW_API std::vector<std::map<std::string, torch::Tensor>> ReadH5Labels(
    const std::string& path, const std::vector<std::string>& frame_keys);

/// Add (or replace) the dataset `method` — predicted absolute flow [N, 3] float32 for all N points
/// of the frame — in group `frame_key` of an existing scene file, as OpenSceneFlow's save.py does.
TEFLOW_API void WriteH5Prediction(const std::string& path,
                                  const std::string& frame_key,
                                  const std::string& method,
                                  const torch::Tensor& flow);

/// Scene file `source` with label datasets added to its frame groups, at `destination` (may equal
/// `source`: in place). The file is copied byte for byte to `<destination>.tmp`, each label
/// (one value per point, [N], stored in its tensor's dtype) replaces or adds the dataset of its
/// name in its frame's group — overwritten in place when type and shape match, so relabelling
/// does not grow the file — and the copy is renamed over `destination`: readers never see a half
/// written file, and every other dataset, attribute and group stays exactly as it was. Throws
/// DataError naming file, group and key for a missing group, a label whose length is not the
/// frame's point count, a label named like a scene dataset that is not an OpenSceneFlow label key
/// (data/label_keys.hpp), or a destination that cannot be written (the temporary file is removed).
TEFLOW_API void WriteH5LabelsIntoScene(
    const std::string& source,
    const std::string& destination,
    const std::vector<std::string>& frame_keys,
    const std::vector<std::map<std::string, torch::Tensor>>& labels);

}  // namespace teflow
