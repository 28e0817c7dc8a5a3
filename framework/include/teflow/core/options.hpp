// teflow/core/options.hpp — <Name>Options structs: defaults in the struct, built from YAML by one
// function that rejects unknown keys.
//
// An options struct declares its fields with TEFLOW_ARG (a field with a default, a chainable setter
// and a getter) and lists them once in Visit() with TEFLOW_FIELD, which makes the YAML key the
// field's name by construction, and a one-line description. An option with a fixed set of values
// is an enum whose names are declared once beside it with TEFLOW_ENUM_NAMES (Ceres style: the
// string form exists only in YAML, the code compares enum values). Optional
// Validate(OptionsCheck&) states the constraints with TEFLOW_REQUIRE.
//
//   enum class Norm { kL1, kL2 };
//   TEFLOW_ENUM_NAMES(Norm, {Norm::kL1, "l1"}, {Norm::kL2, "l2"})
//
//   struct FlowMagnitudeOptions {
//     TEFLOW_ARG(double, weight) = 1.0;
//     TEFLOW_ARG(Norm, norm) = Norm::kL2;
//     template <class V> void Visit(V& v) {
//       TEFLOW_FIELD(v, weight, "multiplier of the term");
//       TEFLOW_ENUM(v, norm, "penalty on the residual flow");    // YAML: norm: l1 | l2
//     }
//     void Validate(teflow::OptionsCheck& c) const {
//       TEFLOW_REQUIRE(c, weight_ >= 0, weight, "weight >= 0");
//     }
//   };
//
//   auto options = teflow::OptionsFromConfig<FlowMagnitudeOptions>(node);   // YAML -> struct
//   teflow::ConfigNode resolved = teflow::OptionsToConfig(options);          // struct -> YAML
//   auto docs = teflow::DescribeOptions<FlowMagnitudeOptions>();  // for `teflow plugins --options`
//   FlowMagnitudeOptions().weight(0.5).norm(Norm::kL1);                      // C++ style
//   teflow::EnumName(Norm::kL1);                                             // "l1"
//
// Supported field types: bool, int, int64_t, double, float, std::string, std::vector of int64_t,
// double or std::string, ConfigNode (a free-form subtree, e.g. a plugin's own options), another
// options struct (anything with Visit), and std::vector of options structs; enums through
// TEFLOW_ENUM; a string restricted to a list computed elsewhere (the names of a factory) through
// v.Choice(key, field, names, doc).
#pragma once

#include <cstdint>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "teflow/core/config.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/export.hpp"

/// A field with a default, a chainable setter `name(value)` and a getter `name()`:
///   TEFLOW_ARG(double, lr) = 2e-3;
#define TEFLOW_ARG(T, name)                                \
 public:                                                   \
  auto name(const T& new_##name)->decltype(*this) {        \
    this->name##_ = new_##name;                            \
    return *this;                                          \
  }                                                        \
  const T& name() const noexcept { return this->name##_; } \
  T& name() noexcept { return this->name##_; }             \
  T name##_

/// Visit a field whose YAML key is its name: TEFLOW_FIELD(v, lr, "learning rate") visits `lr_`
/// under the key "lr".
#define TEFLOW_FIELD(v, name, doc) (v).Field(#name, name##_, doc)
/// Visit an enum field (its names declared with TEFLOW_ENUM_NAMES) under the key of its name.
#define TEFLOW_ENUM(v, name, doc) (v).Enum(#name, name##_, doc)
/// A constraint on a field, reported under its key with its value (OptionsCheck::Require).
#define TEFLOW_REQUIRE(c, ok, name, rule) (c).Require(ok, #name, name##_, rule)

/// The YAML names of enum E's values, declared once in E's namespace (found by argument-dependent
/// lookup, so it works inside anonymous namespaces too):
///   TEFLOW_ENUM_NAMES(Norm, {Norm::kL1, "l1"}, {Norm::kL2, "l2"})
#define TEFLOW_ENUM_NAMES(E, ...)                                                        \
  [[maybe_unused]] inline const std::vector<std::pair<E, const char*>>& TeflowEnumNames( \
      const E*) {                                                                        \
    static const std::vector<std::pair<E, const char*>> names{__VA_ARGS__};              \
    return names;                                                                        \
  }

namespace teflow {

/// The YAML name of an enum value (declared with TEFLOW_ENUM_NAMES); "?" for a value not listed.
template <class E>
const char* EnumName(E value) {
  for (const auto& [v, name] : TeflowEnumNames(static_cast<const E*>(nullptr)))
    if (v == value) return name;
  return "?";
}

/// Every name of enum E, in declaration order.
template <class E>
std::vector<std::string> EnumNames() {
  std::vector<std::string> out;
  for (const auto& entry : TeflowEnumNames(static_cast<const E*>(nullptr)))
    out.emplace_back(entry.second);
  return out;
}

/// Sets `out` to the value named `name`; false (and `out` unchanged) when no value has that name.
template <class E>
bool EnumFromName(const std::string& name, E* out) {
  for (const auto& [v, n] : TeflowEnumNames(static_cast<const E*>(nullptr))) {
    if (name == n) {
      *out = v;
      return true;
    }
  }
  return false;
}

/// One documented option, as `teflow plugins --options` prints it.
struct TEFLOW_API OptionDoc {
  std::string key;
  std::string type;           ///< "double", "string", "list of double", "one of: l1, l2", ...
  std::string default_value;  ///< flow YAML of the default
  std::string doc;
};

/// Collects constraint violations of Validate() and throws one ConfigError listing them all.
class TEFLOW_API OptionsCheck {
 public:
  explicit OptionsCheck(const ConfigNode* node) : node_(node) {}
  /// Record "key = value. Violated constraint: rule" unless `ok`.
  template <class T>
  void Require(bool ok, const std::string& key, const T& value, const std::string& rule) {
    if (!ok) {
      std::ostringstream s;
      s << value;
      Fail(key, s.str(), rule);
    }
  }
  void Fail(const std::string& key, const std::string& value, const std::string& rule);
  /// Throws ConfigError when any constraint failed.
  void ThrowIfFailed() const;

 private:
  const ConfigNode* node_;
  std::vector<std::string> failures_;
};

namespace internal {

template <class T, class = void>
struct HasValidate : std::false_type {};
template <class T>
struct HasValidate<
    T,
    std::void_t<decltype(std::declval<const T&>().Validate(std::declval<OptionsCheck&>()))>>
    : std::true_type {};

template <class T>
struct IsVector : std::false_type {};
template <class T>
struct IsVector<std::vector<T>> : std::true_type {};

// Scalar codecs: read a node as T (strict), write T as a node, name T for docs.
TEFLOW_API void Read(const ConfigNode& n, bool& out);
TEFLOW_API void Read(const ConfigNode& n, int& out);
TEFLOW_API void Read(const ConfigNode& n, std::int64_t& out);
TEFLOW_API void Read(const ConfigNode& n, double& out);
TEFLOW_API void Read(const ConfigNode& n, float& out);
TEFLOW_API void Read(const ConfigNode& n, std::string& out);
TEFLOW_API void Read(const ConfigNode& n, ConfigNode& out);
TEFLOW_API ConfigNode Write(bool v);
TEFLOW_API ConfigNode Write(int v);
TEFLOW_API ConfigNode Write(std::int64_t v);
TEFLOW_API ConfigNode Write(double v);
TEFLOW_API ConfigNode Write(float v);
TEFLOW_API ConfigNode Write(const std::string& v);
TEFLOW_API ConfigNode Write(const ConfigNode& v);
inline const char* TypeName(bool*) { return "bool"; }
inline const char* TypeName(int*) { return "int"; }
inline const char* TypeName(std::int64_t*) { return "int"; }
inline const char* TypeName(double*) { return "number"; }
inline const char* TypeName(float*) { return "number"; }
inline const char* TypeName(std::string*) { return "string"; }
inline const char* TypeName(ConfigNode*) { return "map (free-form)"; }

/// Throws unless `n` is a map (null counts as an empty map).
TEFLOW_API void RequireMap(const ConfigNode& n, const std::string& what);
/// Throws unless `n` is a sequence (null counts as empty).
TEFLOW_API void RequireSequence(const ConfigNode& n, const std::string& what);
/// Throws ConfigError for every key of `n` not in `accepted`, naming the accepted keys.
TEFLOW_API void RejectUnknownKeys(const ConfigNode& n,
                                  const std::vector<std::string>& accepted,
                                  const std::string& what);
/// Throws ConfigError when a choice value is not among `choices`.
TEFLOW_API void CheckChoice(const ConfigNode& n,
                            const std::string& value,
                            const std::vector<std::string>& choices);

template <class T>
void ReadAny(const ConfigNode& n, T& out);
template <class T>
ConfigNode WriteAny(const T& v);

class ReadVisitor {
 public:
  explicit ReadVisitor(const ConfigNode& node) : node_(node) {}
  template <class T>
  void Field(const char* key, T& field, const char* /*doc*/) {
    keys_.emplace_back(key);
    if (const ConfigNode* n = node_.Find(key)) ReadAny(*n, field);
  }
  void Choice(const char* key,
              std::string& field,
              const std::vector<std::string>& choices,
              const char* /*doc*/) {
    keys_.emplace_back(key);
    if (const ConfigNode* n = node_.Find(key)) {
      Read(*n, field);
      CheckChoice(*n, field, choices);
    }
  }
  template <class E>
  void Enum(const char* key, E& field, const char* /*doc*/) {
    keys_.emplace_back(key);
    if (const ConfigNode* n = node_.Find(key)) {
      std::string name;
      Read(*n, name);
      CheckChoice(*n, name, EnumNames<E>());
      EnumFromName(name, &field);
    }
  }
  const std::vector<std::string>& keys() const { return keys_; }

 private:
  const ConfigNode& node_;
  std::vector<std::string> keys_;
};

class WriteVisitor {
 public:
  template <class T>
  void Field(const char* key, const T& field, const char* /*doc*/) {
    out_.Set(key, WriteAny(field));
  }
  void Choice(const char* key,
              const std::string& field,
              const std::vector<std::string>&,
              const char*) {
    out_.Set(key, Write(field));
  }
  template <class E>
  void Enum(const char* key, const E& field, const char* /*doc*/) {
    out_.Set(key, Write(std::string(EnumName(field))));
  }
  ConfigNode out_ = ConfigNode::Map();
};

class DocVisitor {
 public:
  template <class T>
  void Field(const char* key, const T& field, const char* doc) {
    docs_.push_back({key, TypeOf(static_cast<T*>(nullptr)), WriteAny(field).ToFlow(), doc});
  }
  void Choice(const char* key,
              const std::string& field,
              const std::vector<std::string>& choices,
              const char* doc) {
    std::string type = "one of:";
    for (std::size_t i = 0; i < choices.size(); ++i) type += (i ? ", " : " ") + choices[i];
    docs_.push_back({key, type, field, doc});
  }
  template <class E>
  void Enum(const char* key, const E& field, const char* doc) {
    Choice(key, EnumName(field), EnumNames<E>(), doc);
  }
  std::vector<OptionDoc> docs_;

 private:
  template <class T>
  static std::string TypeOf(T* p) {
    if constexpr (IsVector<T>::value) {
      return std::string("list of ") + TypeOf(static_cast<typename T::value_type*>(nullptr));
    } else if constexpr (std::is_same_v<T, ConfigNode> || std::is_arithmetic_v<T> ||
                         std::is_same_v<T, std::string>) {
      return TypeName(p);
    } else {
      return "map";
    }
  }
};

template <class T>
struct IsOptions {
  // An options struct is anything that is not a codec type and is a class (has Visit).
  static constexpr bool value = std::is_class_v<T> && !std::is_same_v<T, std::string> &&
                                !std::is_same_v<T, ConfigNode> && !IsVector<T>::value;
};

}  // namespace internal

/// Build an options struct from a YAML map: defaults for absent keys, strict types, unknown keys
/// rejected with the accepted ones, then Validate(). `node` may be null (all defaults).
template <class Options>
Options OptionsFromConfig(const ConfigNode& node) {
  Options options;
  internal::RequireMap(node, "options");
  internal::ReadVisitor reader(node);
  options.Visit(reader);
  internal::RejectUnknownKeys(node, reader.keys(), "options");
  if constexpr (internal::HasValidate<Options>::value) {
    OptionsCheck check(&node);
    options.Validate(check);
    check.ThrowIfFailed();
  }
  return options;
}

/// The options as a YAML map with every field (defaults included), in Visit() order.
template <class Options>
ConfigNode OptionsToConfig(const Options& options) {
  internal::WriteVisitor writer;
  const_cast<Options&>(options).Visit(writer);  // Visit only reads through a WriteVisitor
  return writer.out_;
}

/// Key, type, default and description of every field.
template <class Options>
std::vector<OptionDoc> DescribeOptions() {
  Options options;
  internal::DocVisitor docs;
  options.Visit(docs);
  return docs.docs_;
}

namespace internal {

template <class T>
void ReadAny(const ConfigNode& n, T& out) {
  if constexpr (IsVector<T>::value) {
    RequireSequence(n, "list");
    T values;
    for (const ConfigNode& item : n.items()) {
      typename T::value_type v{};
      ReadAny(item, v);
      values.push_back(std::move(v));
    }
    out = std::move(values);
  } else if constexpr (IsOptions<T>::value) {
    out = OptionsFromConfig<T>(n);
  } else {
    Read(n, out);
  }
}

template <class T>
ConfigNode WriteAny(const T& v) {
  if constexpr (IsVector<T>::value) {
    ConfigNode seq = ConfigNode::Sequence();
    for (const auto& item : v) seq.Append(WriteAny(item));
    return seq;
  } else if constexpr (IsOptions<T>::value) {
    return OptionsToConfig(v);
  } else {
    return Write(v);
  }
}

}  // namespace internal
}  // namespace teflow
