#include "teflow/core/plugin_loader.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <boost/core/demangle.hpp>
#include <boost/dll/shared_library.hpp>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "teflow/core/error.hpp"
#include "teflow/core/log.hpp"
#include "teflow/core/plugin_abi.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

// What dlopen said, without Boost's decoration ("...(dlerror system message: X): Bad file ...").
std::string DlErrorText(const std::string& what) {
  const std::string marker = "dlerror system message: ";
  const std::size_t start = what.find(marker);
  if (start == std::string::npos) return what;
  const std::size_t from = start + marker.size();
  const std::size_t end = what.rfind("):");
  return what.substr(from, end == std::string::npos || end < from ? std::string::npos : end - from);
}

std::string LoadFailureMessage(const std::string& path, const std::string& reason) {
  std::string shown = reason;
  std::string hint;
  const std::string undefined = "undefined symbol: ";
  const std::size_t u = reason.find(undefined);
  if (u != std::string::npos) {
    std::string symbol = reason.substr(u + undefined.size());
    symbol = symbol.substr(0, symbol.find_first_of(" \t\n,"));
    const std::string readable = boost::core::demangle(symbol.c_str());
    if (readable != symbol) shown += " (" + readable + ")";
    hint =
        "the library uses a symbol that no loaded library defines: it was linked without "
        "teflow_core or against a different teflow_core or LibTorch. Rebuild it with "
        "teflow_add_plugin(), which links with --no-undefined so this shows at link time";
  } else if (reason.find("No such file") != std::string::npos) {
    hint = "the file does not exist; check the plugin folder, TEFLOW_PLUGIN_PATH and plugin_dirs";
  } else if (reason.find("ELF") != std::string::npos ||
             reason.find("file too short") != std::string::npos) {
    hint =
        "the file is not a shared library for this machine (truncated, or built for another "
        "platform)";
  } else {
    hint = "check that the file is a teflow plugin built for this installation";
  }
  return "cannot load plugin library\n  library: " + path + "\n  reason : " + shown +
         "\n  hint   : " + hint;
}

std::string OrNull(const char* s) { return s ? s : "(null)"; }

std::string TorchText(std::uint32_t major, std::uint32_t minor) {
  return std::to_string(major) + "." + std::to_string(minor);
}

void CheckDescriptor(const TeflowPluginDescriptor* d, const std::string& path) {
  if (d == nullptr) {
    throw PluginLoadError("plugin library " + path +
                          " returned no descriptor (teflow_plugin_descriptor() gave null)");
  }
  const bool abi_ok = d->abi_version == TEFLOW_PLUGIN_ABI_VERSION;
  const bool torch_ok =
      d->torch_major == TEFLOW_TORCH_VERSION_MAJOR && d->torch_minor == TEFLOW_TORCH_VERSION_MINOR;
  const bool cxx_ok = d->cxx11_abi == TEFLOW_CXX11_ABI;
  if (!abi_ok || !torch_ok || !cxx_ok) {
    std::ostringstream s;
    s << "plugin library " << path << " was built for a different teflow_core\n"
      << "  " << std::left << std::setw(24) << "" << std::setw(12) << "plugin"
      << "this teflow_core\n";
    auto row = [&s](const char* what, const std::string& plugin, const std::string& core, bool ok) {
      s << "  " << std::left << std::setw(24) << what << std::setw(12) << plugin << core
        << (ok ? "" : "   <- differs") << "\n";
    };
    // Only the plain-C fields are read: nothing else of the plugin is trusted yet.
    row("plugin ABI version",
        std::to_string(d->abi_version),
        std::to_string(TEFLOW_PLUGIN_ABI_VERSION),
        abi_ok);
    row("LibTorch",
        TorchText(d->torch_major, d->torch_minor),
        TorchText(TEFLOW_TORCH_VERSION_MAJOR, TEFLOW_TORCH_VERSION_MINOR),
        torch_ok);
    row("_GLIBCXX_USE_CXX11_ABI",
        std::to_string(d->cxx11_abi),
        std::to_string(TEFLOW_CXX11_ABI),
        cxx_ok);
    row("teflow version", OrNull(d->teflow_version), TEFLOW_VERSION_STRING, true);
    s << "  plugin: " << OrNull(d->kind) << "/" << OrNull(d->name) << "\n"
      << "  rebuild the plugin against this teflow_core (same LibTorch and compiler settings)";
    throw PluginAbiError(s.str());
  }
  if (d->kind == nullptr || d->name == nullptr) {
    throw PluginLoadError("plugin library " + path + " has a descriptor without kind or name");
  }
}

}  // namespace

struct PluginLoader::Impl {
  explicit Impl(Registry& r) : registry(r) {}
  Registry& registry;
  std::vector<std::string> loaded;  // canonical paths
};

PluginLoader::PluginLoader(Registry& registry) : impl_(std::make_unique<Impl>(registry)) {}
PluginLoader::~PluginLoader() = default;

PluginLoader& PluginLoader::Global() {
  static PluginLoader* loader = new PluginLoader(Registry::Global());  // leaked: never unloads
  return *loader;
}

std::vector<PluginInfo> PluginLoader::LoadLibrary(const std::string& path) {
  std::error_code ec;
  const std::string canonical = fs::exists(path, ec) ? fs::canonical(path, ec).string() : path;
  if (std::find(impl_->loaded.begin(), impl_->loaded.end(), canonical) != impl_->loaded.end()) {
    return {};
  }
  // Libraries are kept for the life of the process (and pinned with RTLD_NODELETE below).
  static auto* libraries = new std::vector<boost::dll::shared_library>();

  boost::dll::shared_library library;
  try {
    library.load(boost::dll::fs::path(canonical),
                 boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
  } catch (const std::exception& e) {
    throw PluginLoadError(LoadFailureMessage(path, DlErrorText(e.what())));
  }
  if (!library.has(kPluginDescriptorSymbol)) {
    throw PluginLoadError(
        "not a teflow plugin\n  library: " + path + "\n  reason : it does not export '" +
        kPluginDescriptorSymbol +
        "'\n  hint   : end the plugin's registering .cpp with TEFLOW_PLUGIN(Class, Interface, "
        "\"name\", \"summary\"), and keep only plugins in the plugin folders");
  }
  const TeflowPluginDescriptor* descriptor =
      library.get_alias<PluginDescriptorFn>(kPluginDescriptorSymbol)();
  CheckDescriptor(descriptor, path);
  const std::string kind = descriptor->kind;
  const std::string name = descriptor->name;
  if (!library.has(kPluginRegisterSymbol)) {
    throw PluginLoadError(
        "plugin library " + path + " (" + kind + "/" + name + ") has a descriptor but no '" +
        kPluginRegisterSymbol +
        "' entry point\n  hint   : use the TEFLOW_PLUGIN macro, which exports both");
  }

  Registry staging;
  try {
    library.get_alias<PluginRegisterFn>(kPluginRegisterSymbol)(staging);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw PluginLoadError("plugin " + kind + "/" + name +
                          " failed to register\n  library: " + path + "\n  reason : " + e.what());
  }
  const auto staged = staging.Entries();
  if (staged.size() != 1 || staged.front()->info.kind != kind ||
      staged.front()->info.name != name) {
    std::string got;
    for (const PluginEntry* e : staged) got += (got.empty() ? "" : ", ") + e->info.Key();
    throw PluginLoadError(
        "plugin library " + path + " describes itself as " + kind + "/" + name +
        " but registered: " + (got.empty() ? std::string("nothing") : got) +
        "\n  hint   : one library registers exactly the plugin of its descriptor");
  }
  impl_->registry.MergeFrom(staging, canonical);

  // Pin: even if every handle were closed, the code stays mapped.
  if (void* pinned = dlopen(canonical.c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE)) {
    (void)pinned;  // intentionally never closed
  }
  libraries->push_back(std::move(library));
  impl_->loaded.push_back(canonical);
  PluginInfo info;
  info.kind = kind;
  info.name = name;
  info.summary = OrNull(descriptor->summary);
  info.library = canonical;
  TEFLOW_LOG(kDebug) << "loaded plugin " << info.Key() << " from " << canonical;
  return {info};
}

PluginLoadReport PluginLoader::LoadDirectories(const std::vector<std::string>& folders) {
  PluginLoadReport report;
  for (const std::string& folder : folders) {
    report.searched.push_back(folder);
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) continue;
    std::vector<std::string> files;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
      const std::string file = entry.path().filename().string();
      if (entry.is_regular_file(ec) && file.rfind("libteflow_", 0) == 0 &&
          entry.path().extension() == ".so") {
        files.push_back(entry.path().string());
      }
    }
    std::sort(files.begin(), files.end());
    for (const std::string& file : files) {
      try {
        LoadLibrary(file);
      } catch (const PluginLoadError& e) {
        report.failures.push_back(PluginLoadFailure{file, e.what()});
      }
    }
  }
  report.loaded = impl_->loaded;
  return report;
}

std::vector<std::string> PluginLoader::LoadedLibraries() const { return impl_->loaded; }

std::string BundledPluginDir() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&BundledPluginDir), &info) == 0 || info.dli_fname == nullptr) {
    return "";
  }
  std::error_code ec;
  const fs::path core = fs::canonical(info.dli_fname, ec);
  return (core.parent_path() / "teflow" / "plugins").string();
}

std::vector<std::string> PluginSearchPath(const std::vector<std::string>& extra) {
  std::vector<std::string> path;
  const std::string bundled = BundledPluginDir();
  if (!bundled.empty()) path.push_back(bundled);
  if (const char* env = std::getenv("TEFLOW_PLUGIN_PATH")) {
    std::stringstream s(env);
    std::string item;
    while (std::getline(s, item, ':'))
      if (!item.empty()) path.push_back(item);
  }
  path.insert(path.end(), extra.begin(), extra.end());
  return path;
}

}  // namespace teflow
