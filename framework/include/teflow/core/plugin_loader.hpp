// teflow/core/plugin_loader.hpp — opens plugin libraries, checks their ABI descriptor, registers.
//
// Rules (reference/engineering-anchors.md §5): libraries are opened with RTLD_NOW | RTLD_LOCAL so a
// missing symbol fails at start-up, pinned with RTLD_NODELETE and kept for the life of the process
// (never unloaded: plugin code owns vtables, autograd nodes and std::functions). Load every library
// before any tensor or worker thread exists. Loading the same file twice is a no-op.
//
// Search path, in order: the build's (or installation's) plugin folder next to libteflow_core.so,
// then the folders in TEFLOW_PLUGIN_PATH (colon-separated), then `plugin_dirs` of the experiment.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/core/registry.hpp"

namespace teflow {

/// A library that was found on the search path but could not be loaded.
struct TEFLOW_API PluginLoadFailure {
  std::string library;
  std::string message;  ///< the full PluginLoadError text
};

/// Outcome of loading a set of folders.
struct TEFLOW_API PluginLoadReport {
  std::vector<std::string> searched;  ///< folders, in search order (missing ones included)
  std::vector<std::string> loaded;    ///< libraries registered by this call or earlier
  std::vector<PluginLoadFailure> failures;
};

class TEFLOW_API PluginLoader {
 public:
  /// Loads into `registry` (Registry::Global() for the process-wide loader).
  explicit PluginLoader(Registry& registry);
  ~PluginLoader();
  PluginLoader(const PluginLoader&) = delete;
  PluginLoader& operator=(const PluginLoader&) = delete;

  /// The process-wide loader, filling Registry::Global().
  static PluginLoader& Global();

  /// Open one library, check its descriptor, register its plugin. Returns the plugins it added
  /// (empty when the file was already loaded). Throws:
  ///  - PluginLoadError: cannot open (missing file, undefined symbol), not a teflow plugin (no
  ///    descriptor), registration failed or registered something other than its descriptor says;
  ///  - PluginAbiError: ABI version, LibTorch major.minor or C++ string ABI differ;
  ///  - DuplicatePluginError: the key is already registered by another library.
  std::vector<PluginInfo> LoadLibrary(const std::string& path);

  /// Load every `libteflow_*.so` in each folder (folders that do not exist are skipped). Failures
  /// are collected in the report, not thrown, so one broken file does not hide the others.
  PluginLoadReport LoadDirectories(const std::vector<std::string>& folders);

  /// Libraries loaded so far (canonical paths).
  std::vector<std::string> LoadedLibraries() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The folder with the plugins built or installed alongside libteflow_core.so
/// (<libdir>/teflow/plugins).
TEFLOW_API std::string BundledPluginDir();

/// BundledPluginDir(), then TEFLOW_PLUGIN_PATH entries, then `extra` (e.g. YAML plugin_dirs).
TEFLOW_API std::vector<std::string> PluginSearchPath(const std::vector<std::string>& extra = {});

}  // namespace teflow
