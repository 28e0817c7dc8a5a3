// teflow/data/index_files.hpp — OpenSceneFlow's index files: index_total.pkl (every frame of
// every scene) and index_eval.pkl (the evaluated frames), pickled Python lists of
// [scene_id, timestamp] string pairs.
//
// The reader understands the pickle opcodes such lists use in protocols 2 to 5 (the default of
// Python 3.8+ is 4): PROTO, FRAME, EMPTY_LIST, MARK, APPEND(S), (SHORT_/BIN)UNICODE, memo
// PUT/GET/MEMOIZE, STOP. Anything else is a DataError naming the file, offset and opcode; nothing
// is executed. The writer emits protocol 2, which every Python 3 unpickles.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow {

struct TEFLOW_API IndexEntry {
  std::string scene;      ///< scene id (the .h5 file name without extension)
  std::string timestamp;  ///< frame group name
  bool operator==(const IndexEntry& o) const {
    return scene == o.scene && timestamp == o.timestamp;
  }
};

/// Read an index file. Throws DataError for a missing, truncated or malformed file, or an entry
/// that is not a pair of strings (naming the entry).
TEFLOW_API std::vector<IndexEntry> ReadIndexPkl(const std::string& path);

/// Write an index file atomically (temporary file, then rename).
TEFLOW_API void WriteIndexPkl(const std::string& path, const std::vector<IndexEntry>& entries);

/// index_total of a folder of .h5 scenes: scenes sorted by file name (the reference uses the
/// directory-listing order, which depends on the filesystem), frames in each scene's order.
TEFLOW_API std::vector<IndexEntry> BuildIndexTotal(const std::string& folder);

/// index_eval of a folder, OpenSceneFlow's rule for datasets without official masks
/// (tools/create_evalpkl.py): per scene, frames min_index + margin, + interval, ... before
/// max_index − margin, kept only with at least `min_points` non-ground points.
TEFLOW_API std::vector<IndexEntry> BuildIndexEval(const std::string& folder,
                                                  int interval = 5,
                                                  int margin = 10,
                                                  int64_t min_points = 10000);

/// One line per scene of `folder` that gives `eval` (BuildIndexEval's result with the same
/// arguments) no frame, saying why: fewer than 2 · margin + 1 frames (21 by default), or too few
/// non-ground points in every candidate frame (naming the most found). Empty when every scene has
/// an evaluated frame.
TEFLOW_API std::vector<std::string> IndexEvalShortfalls(const std::string& folder,
                                                        const std::vector<IndexEntry>& eval,
                                                        int interval = 5,
                                                        int margin = 10,
                                                        int64_t min_points = 10000);

}  // namespace teflow
