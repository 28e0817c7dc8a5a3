// teflow/core/files.hpp — writing result files safely, and reading them back.
//
// Every file the project writes goes through AtomicWrite: the content goes to `path`.tmp, which is
// renamed over `path` only once it is complete. A full disk, a missing permission or an I/O error
// therefore never leaves a half-written file under the final name nor a temporary behind, and the
// previous file stays as it was; the WriteError says which file, why, and how much space is free.
#pragma once

#include <functional>
#include <string>

#include "teflow/core/error.hpp"
#include "teflow/core/export.hpp"

namespace teflow {

/// A file could not be written (no space, no permission, an I/O error): names the file, the
/// cause and the free space of its folder.
class TEFLOW_API WriteError : public Error {
 public:
  explicit WriteError(const std::string& message);
  ~WriteError() override;
};

/// Writes `path` through its temporary: `write(temporary)` creates the file `temporary` (the
/// project's files are serialised in memory and written by WriteFileAtomically's WriteBytes; a
/// file too large for memory would stream here) and throws on failure, then the temporary is
/// renamed over `path`. Missing parent folders are created. On a failure the temporary is removed
/// and `path` is left untouched: a WriteError (from the writer, or any std::exception such as a
/// LibTorch error) becomes a WriteError naming `path`, the cause and the free space; the writer's
/// other teflow::Error (bad content: a DataError, ShapeError ...) is rethrown as it is.
TEFLOW_API void AtomicWrite(const std::string& path,
                            const std::function<void(const std::string& temporary)>& write);

/// `bytes` into the file `file`, replacing it (no temporary: the writer AtomicWrite calls).
/// Throws WriteError with the system's reason (e.g. "No space left on device").
TEFLOW_API void WriteBytes(const std::string& file, const std::string& bytes);

/// AtomicWrite of `bytes`.
TEFLOW_API void WriteFileAtomically(const std::string& path, const std::string& bytes);

/// Appends `text` to `path` (a log that grows line by line, created when missing). Throws
/// WriteError naming the file, the cause and the free space when it cannot be written.
TEFLOW_API void AppendToFile(const std::string& path, const std::string& text);

/// Whether this process may write `path` (a file or a folder): access(2) allows it and the mode
/// has a write bit — so a folder made read-only with chmod counts as read-only even for root,
/// whom access(2) would let write. A path that does not exist is not writable.
TEFLOW_API bool IsWritable(const std::string& path);

/// The whole content of `path`. Throws Error naming the file when it cannot be read.
TEFLOW_API std::string ReadFileText(const std::string& path);

}  // namespace teflow
