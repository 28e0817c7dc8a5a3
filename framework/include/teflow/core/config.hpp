// teflow/core/config.hpp — the configuration tree: YAML values that remember where they came from.
//
// A ConfigNode is a null, a scalar (kept as the text written), a sequence or an ordered map. Every
// node carries its SourceLocation (file:line:column, or the --set argument or profile that produced
// it) and its dotted YAML path ("supervisor.options.weight", "eval.metrics[0].name"), so every
// error about a value can say exactly where that value was written. Trees are plain values: copy
// freely.
//
// Typed reads (AsBool, AsInt, AsDouble, AsString) are strict: "1.5" is not an integer, "yes" is
// not a boolean, a quoted "true" is a string. Failures throw ConfigError with location and path.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow {

/// Where a configuration value was written. line/column are 1-based; 0 means "not from a file".
struct TEFLOW_API SourceLocation {
  std::string file;  ///< file path as given, or a description such as "--set train.lr=1e-3"
  int line = 0;
  int column = 0;
  /// "file:line:column", or just "file" when line is 0, or "<default>" when nothing is known.
  std::string ToString() const;
};

class TEFLOW_API ConfigNode {
 public:
  enum class Type { kNull, kScalar, kSequence, kMap };
  using MapEntry = std::pair<std::string, ConfigNode>;

  ConfigNode() = default;
  static ConfigNode Null(SourceLocation where = {});
  static ConfigNode Scalar(std::string text, SourceLocation where = {}, bool quoted = false);
  static ConfigNode Sequence(SourceLocation where = {});
  static ConfigNode Map(SourceLocation where = {});

  Type type() const { return type_; }
  bool IsNull() const { return type_ == Type::kNull; }
  bool IsScalar() const { return type_ == Type::kScalar; }
  bool IsSequence() const { return type_ == Type::kSequence; }
  bool IsMap() const { return type_ == Type::kMap; }
  /// "null", "scalar", "sequence" or "map", for messages.
  std::string TypeName() const;

  const SourceLocation& where() const { return where_; }
  const std::string& path() const { return path_; }
  /// "where: path" — the prefix of every error message about this node.
  std::string Context() const;

  // ---- scalars -------------------------------------------------------------------------------
  const std::string& text() const { return text_; }  ///< the scalar as written ("" otherwise)
  bool quoted() const { return quoted_; }
  std::string AsString() const;  ///< any scalar (numbers too); throws for maps, sequences, null
  bool AsBool() const;           ///< exactly true/false (also True/False/TRUE/FALSE)
  std::int64_t AsInt() const;    ///< decimal integer, the whole text
  double AsDouble() const;       ///< decimal or scientific, .inf/-.inf/.nan as YAML spells them

  // ---- sequences -----------------------------------------------------------------------------
  std::size_t size() const;  ///< items of a sequence, entries of a map, 0 otherwise
  const std::vector<ConfigNode>& items() const { return items_; }
  std::vector<ConfigNode>& items() { return items_; }
  void Append(ConfigNode item);

  // ---- maps ----------------------------------------------------------------------------------
  const std::vector<MapEntry>& entries() const { return entries_; }
  std::vector<MapEntry>& entries() { return entries_; }
  std::vector<std::string> Keys() const;
  bool Has(const std::string& key) const { return Find(key) != nullptr; }
  const ConfigNode* Find(const std::string& key) const;
  ConfigNode* Find(const std::string& key);
  /// The value under `key`; throws ConfigError ("missing key ... accepted here: ...") when absent.
  const ConfigNode& At(const std::string& key) const;
  /// Insert or replace `key` (keeps the position of an existing key).
  void Set(const std::string& key, ConfigNode value);
  /// Remove `key` if present; returns whether it was.
  bool Erase(const std::string& key);

  /// Recompute path() of this node and everything below, with this node at `root_path`.
  void SetPaths(const std::string& root_path = "");
  void SetLocation(SourceLocation where) { where_ = std::move(where); }

  /// The tree as YAML text (block maps, flow sequences of scalars), for plans and saved configs.
  std::string ToYaml(int indent = 0) const;
  /// One-line flow form: {a: 1, b: [2, 3]}.
  std::string ToFlow() const;

 private:
  [[noreturn]] void ThrowType(const std::string& wanted) const;

  Type type_ = Type::kNull;
  std::string text_;
  bool quoted_ = false;
  std::vector<ConfigNode> items_;
  std::vector<MapEntry> entries_;
  SourceLocation where_;
  std::string path_;
};

/// Join a parent path and a key: ("a.b", "c") -> "a.b.c"; ("", "c") -> "c".
TEFLOW_API std::string JoinPath(const std::string& parent, const std::string& key);

/// Deep merge: maps merge key by key (recursively); anything else in `over` replaces `base`.
/// Locations of the winning values are kept. Used for `extends:`, profiles, variants and --set.
TEFLOW_API ConfigNode DeepMerge(const ConfigNode& base, const ConfigNode& over);

/// Set the value at a dotted path ("train.lr"), creating intermediate maps. A path segment that
/// runs into a scalar or sequence throws ConfigError naming `origin`.
TEFLOW_API void SetAtPath(ConfigNode& root,
                          const std::string& dotted_path,
                          ConfigNode value,
                          const SourceLocation& origin);

/// Throws ConfigError naming `origin` unless `dotted_path` is a valid key path
/// (snake_case keys joined by dots, each optionally indexed: eval.metrics[0].name).
TEFLOW_API void ValidateKeyPath(const std::string& dotted_path, const SourceLocation& origin);

/// Value at a dotted path, or nullptr.
TEFLOW_API const ConfigNode* FindAtPath(const ConfigNode& root, const std::string& dotted_path);

}  // namespace teflow
