// teflow/core/plugin_ref.hpp — a plugin named in a configuration: {name, options}. The kind comes
// from where it is named (an experiment's section, or a plugin's own option, as teacher_flow's
// `solver`); Registry::Create<Kind>(ref.name(), ref.options()) builds it.
#pragma once

#include <string>

#include "teflow/core/config.hpp"
#include "teflow/core/export.hpp"
#include "teflow/core/options.hpp"

namespace teflow {

/// A plugin named by an experiment: the kind comes from the section it is in.
struct TEFLOW_API PluginRef {
  TEFLOW_ARG(std::string, name) = "";
  TEFLOW_ARG(ConfigNode, options) = ConfigNode::Map();
  template <class V>
  void Visit(V& v) {
    TEFLOW_FIELD(v, name, "registry name of the plugin (its kind is given by the section)");
    TEFLOW_FIELD(v, options, "the plugin's own options (see `teflow plugins --options KEY`)");
  }
  void Validate(OptionsCheck& c) const { c.Require(!name_.empty(), "name", "\"\"", "name is set"); }
};

}  // namespace teflow
