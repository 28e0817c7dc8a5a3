// teflow/core/error.hpp — the one exception hierarchy of teflow.
//
// Every user-facing failure is a teflow::Error (a std::runtime_error) whose what() is a complete,
// actionable message: the file, YAML path or library, the bad value, the rule it broke and what
// would be accepted. Programmer contracts inside hot code use TORCH_CHECK instead.
//
//   Error
//   ├── ConfigError            bad YAML file, key or value (carries file:line:column and the path)
//   ├── PluginNotFoundError    no plugin registered under kind/name (lists the available ones)
//   ├── PluginLoadError        a library could not be opened or registered
//   │   ├── PluginAbiError     the descriptor disagrees with this teflow_core ("rebuild the
//   plugin") │   └── DuplicatePluginError  two libraries register the same kind/name ├── DataError
//   bad input data (h5 group/key, file, frame) └── ShapeError             a tensor contract at a
//   plugin boundary was violated
//
// All destructors are defined out of line in libteflow_core.so (the key function), so the vtables
// and type_info live once, in the core, and catch clauses work across plugin boundaries.
#pragma once

#include <stdexcept>
#include <string>

#include "teflow/core/export.hpp"

namespace teflow {

class TEFLOW_API Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message);
  ~Error() override;
};

class TEFLOW_API ConfigError : public Error {
 public:
  explicit ConfigError(const std::string& message);
  ~ConfigError() override;
};

class TEFLOW_API PluginNotFoundError : public Error {
 public:
  explicit PluginNotFoundError(const std::string& message);
  ~PluginNotFoundError() override;
};

class TEFLOW_API PluginLoadError : public Error {
 public:
  explicit PluginLoadError(const std::string& message);
  ~PluginLoadError() override;
};

class TEFLOW_API PluginAbiError : public PluginLoadError {
 public:
  explicit PluginAbiError(const std::string& message);
  ~PluginAbiError() override;
};

class TEFLOW_API DuplicatePluginError : public PluginLoadError {
 public:
  explicit DuplicatePluginError(const std::string& message);
  ~DuplicatePluginError() override;
};

class TEFLOW_API DataError : public Error {
 public:
  explicit DataError(const std::string& message);
  ~DataError() override;
};

class TEFLOW_API ShapeError : public Error {
 public:
  explicit ShapeError(const std::string& message);
  ~ShapeError() override;
};

}  // namespace teflow
