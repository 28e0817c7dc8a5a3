// teflow/data/label_keys.hpp — the self-supervision label datasets OpenSceneFlow reads from a frame
// group of a scene file, with the dtype its code casts them to (src/autolabel.py, reference/
// data-and-evaluation.md §2) and which of its `ssl_label` functions needs each:
//
//   key           shape  dtype   meaning                                         ssl_label
//   dufo          (N,)   uint8   1 = dynamic (DUFOMap), 0 = static                seflow_auto,
//   seflowpp_auto dufocluster   (N,)   int16   clusters of the dynamic points, 0 = none/noise
//   seflow_auto cluster       (N,)   int16   clusters of all non-ground points, 0 = none
//   seflowpp_auto nnd           (N,)   uint8   1 = NN distance to frame t+1 in [0.14, 4.4) m
//   seflowpp_auto
//
// These are the keys teflow's label stage produces under the same names; other label-stage outputs
// (e.g. icp_poses' "pose_refined") stay in teflow's sidecar and never go into a scene file.
#pragma once

#include <c10/core/ScalarType.h>

#include <string>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow {

struct TEFLOW_API OpenSceneFlowLabelKey {
  const char* key;
  c10::ScalarType dtype;
  const char* ssl_labels;  ///< the OpenSceneFlow ssl_label functions that read it
};

/// The table above, in its order.
TEFLOW_API const std::vector<OpenSceneFlowLabelKey>& OpenSceneFlowLabelKeys();

/// The entry of `key`, or nullptr when OpenSceneFlow does not read such a label.
TEFLOW_API const OpenSceneFlowLabelKey* FindOpenSceneFlowLabelKey(const std::string& key);

}  // namespace teflow
