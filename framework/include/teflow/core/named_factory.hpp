// teflow/core/named_factory.hpp — a closed table of makers chosen by a configuration string
// (train.optimizer, train.scheduler.name): the one list of accepted names, used by the option's
// choice check, its documentation and the error for an unknown name.
//
//   const NamedFactory<Schedule, const TrainSection&> factory("train.scheduler.name", {
//       {"none", [](const TrainSection& t) { return std::make_unique<Constant>(t.lr()); }}, ...});
//   std::unique_ptr<Schedule> s = factory.Make("none", train);
//
// Plugins are the open extension point (teflow/core/registry.hpp); a NamedFactory is for the few
// engine choices whose set is fixed by the framework.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "teflow/core/error.hpp"

namespace teflow {

template <class Product, class... Args>
class NamedFactory {
 public:
  using Maker = std::function<std::unique_ptr<Product>(Args...)>;

  /// `key` names the option in errors, e.g. "train.optimizer".
  NamedFactory(std::string key, std::vector<std::pair<std::string, Maker>> makers)
      : key_(std::move(key)), makers_(std::move(makers)) {
    for (const auto& entry : makers_) names_.push_back(entry.first);
  }

  /// The accepted names, in table order.
  const std::vector<std::string>& names() const { return names_; }

  /// Throws ConfigError "<key>: '<name>' is not one of: a, b, c" for an unknown name.
  std::unique_ptr<Product> Make(const std::string& name, Args... args) const {
    for (const auto& [known, maker] : makers_)
      if (known == name) return maker(std::forward<Args>(args)...);
    std::string accepted;
    for (const std::string& n : names_) accepted += (accepted.empty() ? "" : ", ") + n;
    throw ConfigError(key_ + ": '" + name + "' is not one of: " + accepted);
  }

 private:
  std::string key_;
  std::vector<std::pair<std::string, Maker>> makers_;
  std::vector<std::string> names_;
};

}  // namespace teflow
