// teflow/run/view_export.hpp — `teflow view`: one scene's frames, with labels, ground truth,
// predictions and TeFlow's cluster votes, written as a static folder the browser page of viewer/web
// reads (three.js; `teflow view --serve` serves it on the loopback).
//
// The folder:
//   index.html, viewer.js, viewer.css        the page (copied from viewer/web/)
//   three/three.module.js, three.core.js,    three.js and its orbit camera (copied from
//   three/OrbitControls.js                   viewer/node_modules/three, installed by setup.sh)
//   manifest.json                            scene, frames, views, files, the colour wheel
//   frames/<t>/points.f32                    [N, 3] float32, sensor frame of t, metres
//   frames/<t>/flow.f32                      [N, 3] float32 ground-truth residual flow t -> t+1
//                                            (absolute flow − ego-motion flow), m/frame
//   frames/<t>/pred<k>.f32                   [N, 3] float32 prediction k's residual flow
//   frames/<t>/ground.u8  dynamic.u8  valid.u8   [N] uint8 0/1 (ground mask, DUFOMap label,
//                                            flow_is_valid)
//   frames/<t>/cluster.i16  instance.i16     [N] int16 (dufocluster, ground-truth instance id)
//   frames/<t>/class.u8                      [N] uint8 meta-class of the AV2 category (0 =
//   background,
//                                            1 car, 2 other vehicles, 3 pedestrian, 4 wheeled VRU,
//                                            255 = a category the metric ignores)
//   frames/<t>/votes.json                    `teflow supervise --json` of the window at t
// All binaries are little-endian, one value per point in the order of points.f32; a file is absent
// when the source has no such data for that frame (the manifest lists what each frame has).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/run/experiment.hpp"
#include "teflow/run/supervise.hpp"

namespace teflow {

/// One prediction to show beside the ground truth.
struct TEFLOW_API ViewPrediction {
  std::string name;    ///< the view's title (e.g. "both")
  std::string folder;  ///< a `teflow predict --out` folder: <folder>/<scene>.h5 with `key`;
                       ///< "" = `key` is a dataset of the scene files themselves
  std::string key = "prediction";  ///< the dataset: absolute flow [N, 3] float32
};

struct TEFLOW_API ViewRequest {
  DataSection data;           ///< synth:<preset> | h5:<folder> | kitti:<folder>
  std::string split = "val";  ///< which split of the source
  std::string scene;          ///< scene name ("" = the split's first)
  int64_t first_frame = 0;
  int64_t frames = 0;  ///< how many frames from first_frame (0 = to the scene's end)
  std::vector<ViewPrediction> predictions;
  std::string labels;  ///< folder of label sidecars (<labels>/<scene>.h5); "" = label_chain's
                       ///< cached folder when it exists, else the scene's own datasets
  std::vector<PluginRef> label_chain;  ///< an experiment's chain (its labels-<hash>/ in the cache)
  bool votes = false;  ///< run `supervise` on every frame with a window and write votes.json
  SuperviseRequest supervise;  ///< its supervisor, options, checkpoint, backbone (data, scene,
                               ///< frame and labels are filled in per frame)
  std::string out;             ///< the folder to write (created; files in it are replaced)
  double max_flow = 1.0;       ///< the colour wheel's radius (m/frame) the page starts with
  double max_error = 0.5;      ///< the error colour scale's top (m) the page starts with
};

struct TEFLOW_API ViewSummary {
  std::string scene, source, labels_from;
  int64_t frames = 0, max_points = 0, vote_frames = 0;
  int64_t bytes = 0;               ///< the folder's size
  std::vector<std::string> views;  ///< "ground truth", then each prediction's name
};

/// Writes the folder. Throws DataError naming the file, scene or frame: a missing scene (listing
/// those of the split), a prediction folder without the scene's file or whose frames do not match
/// the scene's (keys or point counts), a label sidecar that does not match; ConfigError for a frame
/// range outside the scene, votes over a source that is not .h5 scenes, or viewer files that are
/// not installed (naming what to run).
TEFLOW_API ViewSummary WriteViewFolder(const ViewRequest& request);

/// Where the page and three.js are read from: $TEFLOW_VIEWER_DIR, else the source tree's viewer/.
TEFLOW_API std::string ViewerDir();

}  // namespace teflow
