// teflow/core/files.hpp — writing result files safely, and reading them back.
#pragma once

#include <string>

#include "teflow/core/export.hpp"

namespace teflow {

/// Write `bytes` to `path` through `path`.tmp and a rename, creating missing parent folders, so a
/// crash or a full disk never leaves a half-written file under the final name. Throws Error naming
/// the file.
TEFLOW_API void WriteFileAtomically(const std::string& path, const std::string& bytes);

/// The whole content of `path`. Throws Error naming the file when it cannot be read.
TEFLOW_API std::string ReadFileText(const std::string& path);

}  // namespace teflow
