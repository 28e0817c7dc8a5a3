// teflow/run/label_export.hpp — the label stage's labels where OpenSceneFlow's own training code
// reads them: inside each frame group of the scene files, under OpenSceneFlow's names and dtypes
// (teflow/data/label_keys.hpp), so its HDF5Dataset with `ssl_label: seflow_auto` (dufo,
// dufocluster) or `seflowpp_auto` (dufo, cluster, nnd) trains on them unmodified.
//
//   in place (`teflow label ... --into-scenes`): each .h5 scene file of the split gets the labels;
//     every file and its folder must be writable, checked for all scenes before the first is
//     touched, so a read-only dataset is refused whole with a message naming the folder;
//   copies (`--into-copies DIR`): each scene goes to DIR/<scene>.h5 — an .h5 scene copied byte for
//     byte, any other scene (KITTI) written in OpenSceneFlow's layout (a warning when its frames
//     lack the ground_mask OpenSceneFlow's loader reads) — with its labels, plus index_total.pkl
//     and index_eval.pkl: copied from the source folder when it has them, built with
//     OpenSceneFlow's rule otherwise (scenes too short for any evaluated frame are named).
//
// Each file is written atomically (WriteH5LabelsIntoScene): an interrupted export leaves every
// scene either as it was or fully labelled; running it again rewrites the same labels in place.
// Sidecar keys OpenSceneFlow does not read (e.g. "pose_refined") are listed, not written.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/run/data_stage.hpp"

namespace teflow {

struct TEFLOW_API LabelExportReport {
  std::string folder;  ///< where the labelled scene files are
  int64_t scenes = 0;
  int64_t frames = 0;
  std::vector<std::string> keys;  ///< label datasets written, OpenSceneFlow names, table order
  std::vector<std::string> kept_in_sidecar;  ///< sidecar keys that are not OpenSceneFlow labels
  std::vector<std::string> ssl_labels;  ///< OpenSceneFlow `ssl_label` values the written keys serve
  std::string index;                    ///< how the index files were handled, one line
  std::vector<std::string> warnings;    ///< e.g. scenes without an evaluated frame
};

/// The OpenSceneFlow `ssl_label` functions whose every key is in `keys`: "seflow_auto" needs dufo
/// and dufocluster, "seflowpp_auto" dufo, cluster and nnd.
TEFLOW_API std::vector<std::string> SupportedSslLabels(const std::vector<std::string>& keys);

/// Write the labels of every scene of `split` — read from the sidecars in `label_folder`, where
/// RunLabelStage left them — into the scene files (`copies_dir` empty) or into labelled copies in
/// `copies_dir` (created when missing; must not be the split's own folder). Throws DataError naming
/// the folder or file: a synthetic source (its scenes are teflow's cache), a read-only folder or
/// file, a scene that is not an .h5 file (those three in place), a scene without labels, or labels
/// that no longer fit the scene.
TEFLOW_API LabelExportReport ExportLabelsToScenes(const DataSplit& split,
                                                  const std::string& label_folder,
                                                  const std::string& copies_dir);

}  // namespace teflow
