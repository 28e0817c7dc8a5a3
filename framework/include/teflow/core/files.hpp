// teflow/core/files.hpp — writing result files safely, and reading them back.
#pragma once

#include <string>

#include "teflow/core/export.hpp"

namespace teflow {

/// Write `bytes` to `path` through `path`.tmp and a rename, creating missing parent folders, so a
/// crash or a full disk never leaves a half-written file under the final name. Throws Error naming
/// the file.
TEFLOW_API void WriteFileAtomically(const std::string& path, const std::string& bytes);

/// Whether this process may write `path` (a file or a folder): access(2) allows it and the mode
/// has a write bit — so a folder made read-only with chmod counts as read-only even for root,
/// whom access(2) would let write. A path that does not exist is not writable.
TEFLOW_API bool IsWritable(const std::string& path);

/// The whole content of `path`. Throws Error naming the file when it cannot be read.
TEFLOW_API std::string ReadFileText(const std::string& path);

}  // namespace teflow
