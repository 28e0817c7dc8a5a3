// Loader and registry, one test per failure mode (modelled on pluginlib's utest): unknown name,
// misspelled name, library missing a symbol, ABI mismatch, duplicate key, working plugin.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teflow/api/supervisor.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/plugin_abi.hpp"
#include "teflow/core/plugin_loader.hpp"
#include "test_helpers.hpp"

namespace teflow {
namespace {

std::string Lib(const std::string& folder, const std::string& name) {
  return std::string(TEFLOW_TEST_PLUGIN_DIR) + "/" + folder + "/libteflow_" + name + ".so";
}

using test::ErrorOf;

class Loader : public ::testing::Test {
 protected:
  Registry registry;
  PluginLoader loader{registry};
};

TEST_F(Loader, WorkingPluginRegistersAndCreates) {
  const auto added = loader.LoadLibrary(Lib("good", "good"));
  ASSERT_EQ(added.size(), 1u);
  EXPECT_EQ(added[0].Key(), "supervisor/test_good");
  EXPECT_EQ(added[0].summary, "a working test plugin");
  ASSERT_EQ(registry.List().size(), 1u);
  EXPECT_NE(registry.List()[0].library.find("libteflow_good.so"), std::string::npos);
  auto supervisor = registry.Create<Supervisor>("test_good", ParseYaml("{scale: 3}", "t.yaml"));
  Batch batch;
  batch.windows.resize(1);
  auto terms = supervisor->Compute(batch, {torch::ones({2, 3})});
  EXPECT_DOUBLE_EQ(terms.at(0).value.item<double>(), 18.0);
  // Loading the same file again is a no-op, not a duplicate.
  EXPECT_TRUE(loader.LoadLibrary(Lib("good", "good")).empty());
  EXPECT_EQ(loader.LoadedLibraries().size(), 1u);
  // Options are validated by the plugin's Options struct.
  EXPECT_NE(ErrorOf<ConfigError>([&] {
              registry.Create<Supervisor>("test_good", ParseYaml("{scal: 3}", "t.yaml"));
            }).find("unknown key 'scal' (did you mean 'scale'?)"),
            std::string::npos);
}

TEST_F(Loader, UnknownNameListsEveryPluginOfThatKind) {
  loader.LoadLibrary(Lib("good", "good"));
  const std::string e = ErrorOf<PluginNotFoundError>(
      [&] { registry.Find("supervisor", "nothing_like_it", "x.yaml:3:9: supervisor.name"); });
  EXPECT_NE(e.find("x.yaml:3:9: supervisor.name: no supervisor plugin named 'nothing_like_it'"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("available supervisor plugins: test_good"), std::string::npos) << e;
  EXPECT_EQ(e.find("did you mean"), std::string::npos) << e;
  EXPECT_NE(ErrorOf<PluginNotFoundError>([&] {
              registry.Find("backbone", "x");
            }).find("available backbone plugins: (none)"),
            std::string::npos);
}

TEST_F(Loader, MisspelledNameGetsADidYouMean) {
  loader.LoadLibrary(Lib("good", "good"));
  EXPECT_NE(ErrorOf<PluginNotFoundError>([&] {
              registry.Find("supervisor", "test_god");
            }).find("no supervisor plugin named 'test_god' (did you mean 'test_good'?)"),
            std::string::npos);
  // Misspelled kind.
  EXPECT_NE(ErrorOf<PluginNotFoundError>([&] {
              registry.Find("supervisr", "test_good");
            }).find("unknown plugin kind 'supervisr' (did you mean 'supervisor'?)"),
            std::string::npos);
  // Right name, wrong kind.
  EXPECT_NE(ErrorOf<PluginNotFoundError>([&] {
              registry.Find("backbone", "test_good");
            }).find("note: supervisor/test_good exists, with kind supervisor"),
            std::string::npos);
}

TEST_F(Loader, LibraryWithoutDescriptorIsNotAPlugin) {
  const std::string e =
      ErrorOf<PluginLoadError>([&] { loader.LoadLibrary(Lib("nodesc", "no_descriptor")); });
  EXPECT_NE(e.find("not a teflow plugin"), std::string::npos) << e;
  EXPECT_NE(e.find("libteflow_no_descriptor.so"), std::string::npos) << e;
  EXPECT_NE(e.find("does not export 'teflow_plugin_descriptor'"), std::string::npos) << e;
  EXPECT_NE(e.find("TEFLOW_PLUGIN("), std::string::npos) << e;
}

TEST_F(Loader, UndefinedSymbolNamesLibrarySymbolAndHint) {
  const std::string e =
      ErrorOf<PluginLoadError>([&] { loader.LoadLibrary(Lib("undefined", "undefined_symbol")); });
  EXPECT_NE(e.find("library: " + Lib("undefined", "undefined_symbol")), std::string::npos) << e;
  EXPECT_NE(e.find("undefined symbol: _ZN6teflow24FunctionThatDoesNotExistEi"), std::string::npos)
      << e;
  EXPECT_NE(e.find("(teflow::FunctionThatDoesNotExist(int))"), std::string::npos) << e;
  EXPECT_NE(e.find("--no-undefined"), std::string::npos) << e;
  EXPECT_EQ(e.find("Bad file descriptor"), std::string::npos) << e;
}

TEST_F(Loader, MissingFileIsAClearError) {
  const std::string e =
      ErrorOf<PluginLoadError>([&] { loader.LoadLibrary("/nonexistent/libteflow_x.so"); });
  EXPECT_NE(e.find("No such file"), std::string::npos) << e;
  EXPECT_NE(e.find("TEFLOW_PLUGIN_PATH"), std::string::npos) << e;
}

TEST_F(Loader, AbiMismatchPrintsBothSidesAndSaysRebuild) {
  const std::string abi =
      ErrorOf<PluginAbiError>([&] { loader.LoadLibrary(Lib("abi", "abi_version")); });
  const std::string ours = std::to_string(TEFLOW_PLUGIN_ABI_VERSION);
  const std::string theirs = std::to_string(TEFLOW_PLUGIN_ABI_VERSION + 41u);
  EXPECT_NE(abi.find("plugin ABI version      " + theirs + std::string(12 - theirs.size(), ' ') +
                     ours + "   <- differs"),
            std::string::npos)
      << abi;
  EXPECT_NE(abi.find("teflow version          9.9.9"), std::string::npos) << abi;
  EXPECT_NE(abi.find("rebuild the plugin"), std::string::npos) << abi;
  const std::string torch =
      ErrorOf<PluginAbiError>([&] { loader.LoadLibrary(Lib("torch", "torch_version")); });
  EXPECT_NE(torch.find("LibTorch                2.2         1.13   <- differs"), std::string::npos)
      << torch;
  const std::string cxx =
      ErrorOf<PluginAbiError>([&] { loader.LoadLibrary(Lib("cxx", "cxx_abi")); });
  EXPECT_NE(cxx.find("_GLIBCXX_USE_CXX11_ABI  0           1   <- differs"), std::string::npos)
      << cxx;
  EXPECT_TRUE(registry.List().empty());  // nothing registered, the entry point never ran
}

TEST_F(Loader, DuplicateKeyNamesBothLibraries) {
  loader.LoadLibrary(Lib("good", "good"));
  const std::string e =
      ErrorOf<DuplicatePluginError>([&] { loader.LoadLibrary(Lib("duplicate", "good_again")); });
  EXPECT_NE(e.find("plugin supervisor/test_good is registered twice"), std::string::npos) << e;
  EXPECT_NE(e.find("first : " + std::string(TEFLOW_TEST_PLUGIN_DIR) + "/good/libteflow_good.so"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("second: " + std::string(TEFLOW_TEST_PLUGIN_DIR) +
                   "/duplicate/libteflow_good_again.so"),
            std::string::npos)
      << e;
  EXPECT_EQ(registry.List().size(), 1u);
}

TEST_F(Loader, RegistrationMustMatchTheDescriptor) {
  const std::string e =
      ErrorOf<PluginLoadError>([&] { loader.LoadLibrary(Lib("wrongreg", "wrong_registration")); });
  EXPECT_NE(
      e.find("describes itself as supervisor/declared_name but registered: supervisor/other_name"),
      std::string::npos)
      << e;
  EXPECT_TRUE(registry.List().empty());
}

TEST_F(Loader, DirectoriesCollectFailuresWithoutHidingGoodPlugins) {
  const PluginLoadReport report =
      loader.LoadDirectories({std::string(TEFLOW_TEST_PLUGIN_DIR) + "/good",
                              std::string(TEFLOW_TEST_PLUGIN_DIR) + "/abi",
                              "/nonexistent/folder"});
  EXPECT_EQ(report.searched.size(), 3u);
  EXPECT_EQ(report.loaded.size(), 1u);
  ASSERT_EQ(report.failures.size(), 1u);
  EXPECT_NE(report.failures[0].library.find("libteflow_abi_version.so"), std::string::npos);
  EXPECT_TRUE(registry.Has("supervisor", "test_good"));
}

TEST(PluginSearchPath, BundledFolderThenEnvironmentThenExtra) {
  setenv("TEFLOW_PLUGIN_PATH", "/a:/b", 1);
  const auto path = PluginSearchPath({"/c"});
  unsetenv("TEFLOW_PLUGIN_PATH");
  ASSERT_EQ(path.size(), 4u);
  EXPECT_NE(path[0].find("teflow/plugins"), std::string::npos);
  EXPECT_EQ(path[1], "/a");
  EXPECT_EQ(path[2], "/b");
  EXPECT_EQ(path[3], "/c");
}

}  // namespace
}  // namespace teflow
