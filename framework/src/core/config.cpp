#include "teflow/core/config.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <regex>
#include <sstream>

#include "teflow/core/error.hpp"
#include "teflow/core/suggest.hpp"

namespace teflow {

std::string SourceLocation::ToString() const {
  if (file.empty()) return "<default>";
  if (line <= 0) return file;
  return file + ":" + std::to_string(line) + ":" + std::to_string(column);
}

ConfigNode ConfigNode::Null(SourceLocation where) {
  ConfigNode n;
  n.where_ = std::move(where);
  return n;
}

ConfigNode ConfigNode::Scalar(std::string text, SourceLocation where, bool quoted) {
  ConfigNode n;
  n.type_ = Type::kScalar;
  n.text_ = std::move(text);
  n.quoted_ = quoted;
  n.where_ = std::move(where);
  return n;
}

ConfigNode ConfigNode::Sequence(SourceLocation where) {
  ConfigNode n;
  n.type_ = Type::kSequence;
  n.where_ = std::move(where);
  return n;
}

ConfigNode ConfigNode::Map(SourceLocation where) {
  ConfigNode n;
  n.type_ = Type::kMap;
  n.where_ = std::move(where);
  return n;
}

std::string ConfigNode::TypeName() const {
  switch (type_) {
    case Type::kNull:
      return "null";
    case Type::kScalar:
      return "scalar";
    case Type::kSequence:
      return "sequence";
    case Type::kMap:
      return "map";
  }
  return "?";
}

std::string ConfigNode::Context() const {
  return where_.ToString() + ": " + (path_.empty() ? std::string("<root>") : path_);
}

void ConfigNode::ThrowType(const std::string& wanted) const {
  std::string got = TypeName();
  if (IsScalar()) got = (quoted_ ? "quoted string " : "") + std::string("'") + text_ + "'";
  throw ConfigError(Context() + " = " + got + ": expected " + wanted);
}

std::string ConfigNode::AsString() const {
  if (!IsScalar()) ThrowType("a string");
  return text_;
}

bool ConfigNode::AsBool() const {
  if (IsScalar() && !quoted_) {
    if (text_ == "true" || text_ == "True" || text_ == "TRUE") return true;
    if (text_ == "false" || text_ == "False" || text_ == "FALSE") return false;
  }
  ThrowType("a boolean (true or false)");
}

std::int64_t ConfigNode::AsInt() const {
  static const std::regex kInt("[-+]?[0-9]+");
  if (IsScalar() && !quoted_ && std::regex_match(text_, kInt)) {
    errno = 0;
    const long long v = std::strtoll(text_.c_str(), nullptr, 10);
    if (errno == ERANGE) ThrowType("an integer within 64 bits");
    return static_cast<std::int64_t>(v);
  }
  ThrowType("an integer");
}

double ConfigNode::AsDouble() const {
  static const std::regex kFloat("[-+]?(\\.[0-9]+|[0-9]+(\\.[0-9]*)?)([eE][-+]?[0-9]+)?");
  if (IsScalar() && !quoted_) {
    if (text_ == ".inf" || text_ == "+.inf" || text_ == ".Inf")
      return std::numeric_limits<double>::infinity();
    if (text_ == "-.inf" || text_ == "-.Inf") return -std::numeric_limits<double>::infinity();
    if (text_ == ".nan" || text_ == ".NaN") return std::numeric_limits<double>::quiet_NaN();
    if (std::regex_match(text_, kFloat)) return std::strtod(text_.c_str(), nullptr);
  }
  ThrowType("a number");
}

std::size_t ConfigNode::size() const {
  if (IsSequence()) return items_.size();
  if (IsMap()) return entries_.size();
  return 0;
}

void ConfigNode::Append(ConfigNode item) {
  if (!IsSequence()) ThrowType("a sequence");
  items_.push_back(std::move(item));
}

std::vector<std::string> ConfigNode::Keys() const {
  std::vector<std::string> keys;
  for (const auto& e : entries_) keys.push_back(e.first);
  return keys;
}

const ConfigNode* ConfigNode::Find(const std::string& key) const {
  for (const auto& e : entries_)
    if (e.first == key) return &e.second;
  return nullptr;
}

ConfigNode* ConfigNode::Find(const std::string& key) {
  for (auto& e : entries_)
    if (e.first == key) return &e.second;
  return nullptr;
}

const ConfigNode& ConfigNode::At(const std::string& key) const {
  if (!IsMap()) ThrowType("a map with key '" + key + "'");
  if (const ConfigNode* n = Find(key)) return *n;
  throw ConfigError(Context() + ": missing key '" + key + "'" + DidYouMean(key, Keys()) +
                    "; keys here: " + JoinNames(Keys()));
}

void ConfigNode::Set(const std::string& key, ConfigNode value) {
  if (IsNull()) type_ = Type::kMap;
  if (!IsMap()) ThrowType("a map");
  if (ConfigNode* n = Find(key)) {
    *n = std::move(value);
  } else {
    entries_.emplace_back(key, std::move(value));
  }
}

bool ConfigNode::Erase(const std::string& key) {
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    if (it->first == key) {
      entries_.erase(it);
      return true;
    }
  }
  return false;
}

void ConfigNode::SetPaths(const std::string& root_path) {
  path_ = root_path;
  for (auto& e : entries_) e.second.SetPaths(JoinPath(root_path, e.first));
  for (std::size_t i = 0; i < items_.size(); ++i)
    items_[i].SetPaths(root_path + "[" + std::to_string(i) + "]");
}

namespace {

bool NeedsQuotes(const std::string& s, bool quoted) {
  if (quoted || s.empty()) return true;
  static const std::string kSpecialStart = "!&*-?{}[],#|>@`\"'%: ";
  if (kSpecialStart.find(s.front()) != std::string::npos &&
      !(s.size() > 1 && s[0] == '-' &&
        (std::isdigit(static_cast<unsigned char>(s[1])) || s[1] == '.')))
    return true;
  if (s.back() == ' ' || s.back() == ':') return true;
  return s.find(": ") != std::string::npos || s.find(" #") != std::string::npos ||
         s.find('\n') != std::string::npos || s.find(',') != std::string::npos ||
         s.find('[') != std::string::npos || s.find(']') != std::string::npos ||
         s.find('{') != std::string::npos || s.find('}') != std::string::npos;
}

std::string ScalarText(const ConfigNode& n) {
  if (n.IsNull()) return "null";
  if (!NeedsQuotes(n.text(), n.quoted())) return n.text();
  std::string out = "\"";
  for (char c : n.text()) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

bool IsFlat(const ConfigNode& n) {
  if (n.IsMap()) return n.size() == 0;
  if (!n.IsSequence()) return true;
  for (const ConfigNode& item : n.items())
    if (item.IsMap() || item.IsSequence()) return false;
  return true;
}

}  // namespace

std::string ConfigNode::ToFlow() const {
  switch (type_) {
    case Type::kNull:
    case Type::kScalar:
      return ScalarText(*this);
    case Type::kSequence: {
      std::string out = "[";
      for (std::size_t i = 0; i < items_.size(); ++i) out += (i ? ", " : "") + items_[i].ToFlow();
      return out + "]";
    }
    case Type::kMap: {
      std::string out = "{";
      for (std::size_t i = 0; i < entries_.size(); ++i)
        out += (i ? ", " : "") + entries_[i].first + ": " + entries_[i].second.ToFlow();
      return out + "}";
    }
  }
  return "";
}

std::string ConfigNode::ToYaml(int indent) const {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  std::ostringstream out;
  if (IsMap()) {
    if (entries_.empty()) return pad + "{}\n";
    for (const auto& [key, value] : entries_) {
      if (IsFlat(value)) {
        out << pad << key << ": " << value.ToFlow() << "\n";
      } else {
        out << pad << key << ":\n" << value.ToYaml(indent + 2);
      }
    }
  } else if (IsSequence()) {
    if (IsFlat(*this)) return pad + ToFlow() + "\n";
    for (const ConfigNode& item : items_) {
      if (IsFlat(item) && !item.IsMap()) {
        out << pad << "- " << item.ToFlow() << "\n";
      } else {
        // "- " then the item's first line; later lines indented under it.
        std::string body = item.ToYaml(indent + 2);
        body.replace(0, static_cast<std::size_t>(indent) + 2, pad + "- ");
        out << body;
      }
    }
  } else {
    out << pad << ToFlow() << "\n";
  }
  return out.str();
}

std::string JoinPath(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

ConfigNode DeepMerge(const ConfigNode& base, const ConfigNode& over) {
  if (!base.IsMap() || !over.IsMap()) return over;
  ConfigNode merged = base;
  for (const auto& [key, value] : over.entries()) {
    if (const ConfigNode* existing = merged.Find(key)) {
      merged.Set(key, DeepMerge(*existing, value));
    } else {
      merged.Set(key, value);
    }
  }
  return merged;
}

namespace {

struct PathSegment {
  std::string key;
  long index = -1;  // >= 0 for "key[index]"
};

std::vector<PathSegment> SplitPath(const std::string& dotted, const SourceLocation& origin) {
  static const std::regex kSegment("([A-Za-z0-9_\\-]+)(\\[([0-9]+)\\])?");
  std::vector<PathSegment> segments;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = dotted.find('.', start);
    const std::string part =
        dotted.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    std::smatch m;
    if (!std::regex_match(part, m, kSegment)) {
      throw ConfigError(origin.ToString() + ": '" + dotted +
                        "' is not a valid key path: use dotted snake_case keys such as "
                        "train.lr or eval.metrics[0].name");
    }
    segments.push_back({m[1].str(), m[3].matched ? std::stol(m[3].str()) : -1});
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return segments;
}

}  // namespace

void ValidateKeyPath(const std::string& dotted_path, const SourceLocation& origin) {
  SplitPath(dotted_path, origin);
}

void SetAtPath(ConfigNode& root,
               const std::string& dotted_path,
               ConfigNode value,
               const SourceLocation& origin) {
  const std::vector<PathSegment> segments = SplitPath(dotted_path, origin);
  ConfigNode* node = &root;
  std::string walked;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const PathSegment& seg = segments[i];
    const bool last = i + 1 == segments.size();
    if (node->IsNull()) *node = ConfigNode::Map(origin);
    if (!node->IsMap()) {
      throw ConfigError(origin.ToString() + ": cannot set '" + dotted_path + "': '" + walked +
                        "' is a " + node->TypeName() + ", not a map");
    }
    walked = JoinPath(walked, seg.key);
    ConfigNode* child = node->Find(seg.key);
    if (seg.index < 0) {
      if (last) {
        node->Set(seg.key, std::move(value));
        return;
      }
      if (!child) {
        node->Set(seg.key, ConfigNode::Map(origin));
        child = node->Find(seg.key);
      }
      node = child;
      continue;
    }
    if (!child || !child->IsSequence() || static_cast<std::size_t>(seg.index) >= child->size()) {
      throw ConfigError(
          origin.ToString() + ": cannot set '" + dotted_path + "': '" + walked + "' has no item [" +
          std::to_string(seg.index) + "]" +
          (child && child->IsSequence() ? " (it has " + std::to_string(child->size()) + ")" : ""));
    }
    walked += "[" + std::to_string(seg.index) + "]";
    ConfigNode& item = child->items()[static_cast<std::size_t>(seg.index)];
    if (last) {
      item = std::move(value);
      return;
    }
    node = &item;
  }
}

const ConfigNode* FindAtPath(const ConfigNode& root, const std::string& dotted_path) {
  const ConfigNode* node = &root;
  for (const PathSegment& seg : SplitPath(dotted_path, SourceLocation{"<path>", 0, 0})) {
    if (!node->IsMap()) return nullptr;
    node = node->Find(seg.key);
    if (!node) return nullptr;
    if (seg.index >= 0) {
      if (!node->IsSequence() || static_cast<std::size_t>(seg.index) >= node->size())
        return nullptr;
      node = &node->items()[static_cast<std::size_t>(seg.index)];
    }
  }
  return node;
}

}  // namespace teflow
