// teflow/run/label_stage.hpp — runs an experiment's `labels.chain` of segmenters once per scene
// and keeps the results as label sidecar files (OpenSceneFlow keys; the scene files themselves
// are not modified, so read-only datasets work; run/label_export.hpp writes the labels into
// them when asked):
//
//   <cache_dir>/labels-<key>/<scene>.h5     one group per frame: "dufo", "dufocluster", ...
//   <cache_dir>/labels-<key>/chain.yaml     the resolved chain and the data it labelled
//   <cache_dir>/labels-<key>/<scene>.poses.txt   refined poses (KITTI layout), when the chain
//                                            starts with segmenter/icp_poses
//
// key = hash of the data location, every link's name and resolved options and the label-stage
// version: change an option and the chain runs again; run it twice and the second run reads the
// cache. A scene's file is written atomically after its whole chain ran, so an interrupted run
// loses at most the scene in progress.
//
// In a data-parallel job (a ProcessGroup) every rank runs the stage: the scenes without a sidecar
// are shared out by frame count (dist/shard.hpp ShareByCost), each rank labels its share into the
// same folder, and rank 0 reports every scene once all are written. The cache folder must be one
// every rank sees (one machine, or a shared filesystem across machines).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "teflow/api/segmenter.hpp"
#include "teflow/core/export.hpp"
#include "teflow/run/data_stage.hpp"
#include "teflow/run/experiment.hpp"

namespace teflow {

class ProcessGroup;

struct TEFLOW_API LabelStageReport {
  std::string folder;  ///< where the sidecars are
  int64_t scenes = 0;
  int64_t labelled = 0;           ///< scenes labelled by this call
  int64_t cached = 0;             ///< scenes whose labels were already there
  int ranks = 1;                  ///< processes that shared the labelling
  int64_t labelled_here = 0;      ///< of `labelled`, the scenes this process labelled
  std::vector<std::string> keys;  ///< label keys the chain produces, in order
  /// One line per scene: frames, points, share labelled dynamic, clusters per frame.
  std::vector<std::string> scene_lines;
};

/// The sidecar folder of `chain` over `split` (plugins must be loaded: options are resolved
/// through the registry). Throws PluginNotFoundError / ConfigError for a bad chain.
TEFLOW_API std::string LabelFolder(const DataSplit& split,
                                   const std::vector<PluginRef>& chain,
                                   const std::string& cache_dir);

/// Label every scene of `split` that has no sidecar yet; a progress bar with ETA per scene goes to
/// stderr (rank 0's scenes only, in a job). Throws ConfigError when a link consumes a key no
/// earlier link produces. With `group`, every rank must call it with the same arguments; rank 0's
/// report has every scene's line (the others' only their own), and rank 0 throws DataError naming
/// the scene and the rank when a sidecar another rank wrote is not in the folder it sees.
/// DistributedError when a rank is lost meanwhile.
TEFLOW_API LabelStageReport RunLabelStage(const DataSplit& split,
                                          const std::vector<PluginRef>& chain,
                                          const std::string& cache_dir,
                                          int threads,
                                          ProcessGroup* group = nullptr);

/// Runs `chain` over one scene in memory, without sidecars (tools, tests). Same checks as
/// RunLabelStage.
TEFLOW_API SceneLabels LabelScene(const Scene& scene,
                                  const std::vector<PluginRef>& chain,
                                  int threads);

/// Copies each frame's "dufo" and "dufocluster" labels into Frame::dynamic (bool) and
/// Frame::cluster, the fields the window builder reads.
TEFLOW_API void AttachLabels(std::vector<Frame>& frames, const SceneLabels& labels);

/// The labels of one scene from its sidecar. Throws DataError naming the file when absent.
TEFLOW_API SceneLabels LoadSceneLabels(const std::string& folder, const Scene& scene);

}  // namespace teflow
