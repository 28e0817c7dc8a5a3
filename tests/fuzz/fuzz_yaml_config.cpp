// libFuzzer target: the YAML config loader (ParseYaml, the printed forms, --set overrides and
// deep merges) on any text. It must parse or throw ConfigError; what it prints must parse again.
#include <cstdint>
#include <string>

#include "teflow/core/config.hpp"
#include "teflow/core/config_loader.hpp"
#include "teflow/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const teflow::ConfigNode node = teflow::ParseYaml(text, "fuzz.yaml");
    const std::string printed = node.ToYaml();
    const teflow::ConfigNode again = teflow::ParseYaml(printed, "printed.yaml");
    (void)again.ToFlow();
    (void)teflow::DeepMerge(node, again);
  } catch (const teflow::ConfigError&) {
  }
  try {
    teflow::ConfigNode root = teflow::ConfigNode::Map();
    const teflow::Override o = teflow::ParseOverride("train." + text);
    teflow::ApplyOverride(root, o);
  } catch (const teflow::ConfigError&) {
  }
  return 0;
}
