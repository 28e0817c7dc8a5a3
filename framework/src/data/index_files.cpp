#include "teflow/data/index_files.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <utility>
#include <variant>

#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"
#include "teflow/data/h5_scene.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

// The unpickler's values: strings, marks and lists. A list is a position in the reader's arena of
// lists (so memoised lists see later appends), never an owning pointer: a pickle that appends a
// list into itself or nests lists without end (found by fuzzing: shared_ptr cycles leaked) costs no
// memory beyond the arena and no recursion when it is freed.
struct Mark {};
struct ListRef {
  std::size_t at;
};
struct Value {
  std::variant<Mark, std::string, ListRef> v;
};

class Reader {
 public:
  Reader(const std::string& bytes, const std::string& path) : b_(bytes), path_(path) {}

  Value Run() {
    while (true) {
      if (pos_ >= b_.size()) Fail("ends before the STOP opcode (truncated file?)");
      const std::size_t at = pos_;
      const unsigned char op = static_cast<unsigned char>(b_[pos_++]);
      switch (op) {
        case 0x80:
          Take(1);
          break;  // PROTO
        case 0x95:
          Take(8);
          break;   // FRAME
        case ']':  // EMPTY_LIST
          lists_.emplace_back();
          stack_.push_back({ListRef{lists_.size() - 1}});
          break;
        case '(':
          stack_.push_back({Mark{}});
          break;  // MARK
        case 0x8c:
          Push(Take(Uint(1)));
          break;  // SHORT_BINUNICODE
        case 'X':
          Push(Take(Uint(4)));
          break;  // BINUNICODE
        case 0x8d:
          Push(Take(Uint(8)));
          break;  // BINUNICODE8
        case 0x94:
          memo_[memo_.size()] = Top(at);
          break;  // MEMOIZE
        case 'q':
          memo_[Uint(1)] = Top(at);
          break;  // BINPUT
        case 'r':
          memo_[Uint(4)] = Top(at);
          break;  // LONG_BINPUT
        case 'h':
          stack_.push_back(Memo(Uint(1), at));
          break;  // BINGET
        case 'j':
          stack_.push_back(Memo(Uint(4), at));
          break;     // LONG_BINGET
        case 'a': {  // APPEND
          Value item = Pop(at);
          lists_[ListAt(stack_.size() - 1, at)].push_back(item);
          break;
        }
        case 'e': {  // APPENDS
          std::size_t mark = stack_.size();
          while (mark > 0 && !std::holds_alternative<Mark>(stack_[mark - 1].v)) --mark;
          if (mark == 0) Fail("APPENDS without MARK", at);
          const std::size_t list = ListAt(mark - 2, at);
          for (std::size_t i = mark; i < stack_.size(); ++i) lists_[list].push_back(stack_[i]);
          stack_.resize(mark - 1);
          break;
        }
        case '.': {  // STOP
          if (stack_.size() != 1)
            Fail("STOP with " + std::to_string(stack_.size()) + " values on the stack", at);
          return stack_.back();
        }
        default: {
          char hex[8];
          std::snprintf(hex, sizeof hex, "0x%02x", op);
          Fail(std::string("unsupported pickle opcode ") + hex +
                   " (an index file holds only lists of string pairs)",
               at);
        }
      }
    }
  }

 private:
  [[noreturn]] void Fail(const std::string& what,
                         std::size_t at = static_cast<std::size_t>(-1)) const {
    throw DataError(path_ +
                    (at == static_cast<std::size_t>(-1) ? "" : ": byte " + std::to_string(at)) +
                    ": " + what);
  }
  std::string Take(std::uint64_t n) {
    // n - not pos_ + n - against what is left: a length near 2^64 (BINUNICODE8) must not wrap
    // around to a small sum and send the reader back to an earlier byte, forever.
    if (n > b_.size() - pos_) Fail("truncated");
    std::string s = b_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  std::uint64_t Uint(int n) {
    const std::string s = Take(static_cast<std::uint64_t>(n));
    std::uint64_t v = 0;
    for (int i = n - 1; i >= 0; --i)
      v = (v << 8) | static_cast<unsigned char>(s[static_cast<std::size_t>(i)]);
    return v;
  }
  void Push(std::string s) { stack_.push_back({std::move(s)}); }
  Value Top(std::size_t at) const {
    if (stack_.empty()) Fail("memo opcode on an empty stack", at);
    return stack_.back();
  }
  Value Pop(std::size_t at) {
    if (stack_.empty()) Fail("stack underflow", at);
    Value v = stack_.back();
    stack_.pop_back();
    return v;
  }
  Value Memo(std::uint64_t key, std::size_t at) const {
    const auto it = memo_.find(key);
    if (it == memo_.end()) Fail("memo entry " + std::to_string(key) + " is not defined", at);
    return it->second;
  }
  std::size_t ListAt(std::size_t index, std::size_t at) const {
    if (index >= stack_.size() || !std::holds_alternative<ListRef>(stack_[index].v))
      Fail("append to a non-list", at);
    return std::get<ListRef>(stack_[index].v).at;
  }

 public:
  /// The items of a list value (after Run()).
  const std::vector<Value>& Items(const ListRef& list) const { return lists_.at(list.at); }

 private:
  const std::string& b_;
  const std::string& path_;
  std::size_t pos_ = 0;
  std::vector<Value> stack_;
  std::map<std::uint64_t, Value> memo_;
  std::vector<std::vector<Value>> lists_;  // every list made, by position
};

void PutString(std::string& out, const std::string& s) {
  out += 'X';
  const auto n = static_cast<std::uint32_t>(s.size());
  for (int i = 0; i < 4; ++i) out += static_cast<char>((n >> (8 * i)) & 0xff);
  out += s;
}

}  // namespace

std::vector<IndexEntry> ReadIndexPkl(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path + ": cannot read the index file (missing?)");
  std::ostringstream s;
  s << in.rdbuf();
  const std::string bytes = s.str();
  Reader reader(bytes, path);
  const Value root = reader.Run();
  if (!std::holds_alternative<ListRef>(root.v)) throw DataError(path + ": the index is not a list");
  std::vector<IndexEntry> entries;
  const std::vector<Value>& list = reader.Items(std::get<ListRef>(root.v));
  for (std::size_t i = 0; i < list.size(); ++i) {
    const auto* ref = std::get_if<ListRef>(&list[i].v);
    const std::vector<Value>* pair = ref ? &reader.Items(*ref) : nullptr;
    if (!pair || pair->size() != 2 || !std::holds_alternative<std::string>((*pair)[0].v) ||
        !std::holds_alternative<std::string>((*pair)[1].v)) {
      throw DataError(path + ": entry " + std::to_string(i) +
                      " is not a [scene_id, timestamp] pair of strings");
    }
    entries.push_back({std::get<std::string>((*pair)[0].v), std::get<std::string>((*pair)[1].v)});
  }
  return entries;
}

void WriteIndexPkl(const std::string& path, const std::vector<IndexEntry>& entries) {
  std::string out = "\x80\x02]";
  if (!entries.empty()) {
    out += '(';
    for (const IndexEntry& e : entries) {
      out += "](";
      PutString(out, e.scene);
      PutString(out, e.timestamp);
      out += 'e';
    }
    out += 'e';
  }
  out += '.';
  try {
    WriteFileAtomically(path, out);
  } catch (const Error& e) {
    throw DataError(std::string("index file: ") + e.what());
  }
}

namespace {

std::vector<std::string> SceneFiles(const std::string& folder) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder, ec))
    if (e.path().extension() == ".h5") files.push_back(e.path().string());
  if (ec) throw DataError(folder + ": cannot list the folder: " + ec.message());
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

std::vector<IndexEntry> BuildIndexTotal(const std::string& folder) {
  std::vector<IndexEntry> entries;
  for (const std::string& f : SceneFiles(folder)) {
    const H5Scene scene(f);
    for (const std::string& key : scene.frame_keys()) entries.push_back({scene.name(), key});
  }
  return entries;
}

namespace {

// OpenSceneFlow's candidate frames of a scene for index_eval — margin, margin + interval, ...
// before size − margin — with each one's non-ground point count.
std::vector<std::pair<std::string, int64_t>> EvalCandidates(const H5Scene& scene,
                                                            int interval,
                                                            int margin) {
  std::vector<std::pair<std::string, int64_t>> out;
  for (int64_t i = margin; i < scene.size() - margin; i += interval) {
    const Frame frame = scene.Read(i);
    const int64_t ground =
        frame.ground_mask.defined() ? frame.ground_mask.sum().item<int64_t>() : 0;
    out.emplace_back(frame.key, frame.size() - ground);
  }
  return out;
}

}  // namespace

std::vector<IndexEntry> BuildIndexEval(const std::string& folder,
                                       int interval,
                                       int margin,
                                       int64_t min_points) {
  std::vector<IndexEntry> entries;
  for (const std::string& f : SceneFiles(folder)) {
    const H5Scene scene(f);
    for (const auto& [key, non_ground] : EvalCandidates(scene, interval, margin))
      if (non_ground >= min_points) entries.push_back({scene.name(), key});
  }
  return entries;
}

std::vector<std::string> IndexEvalShortfalls(const std::string& folder,
                                             const std::vector<IndexEntry>& eval,
                                             int interval,
                                             int margin,
                                             int64_t min_points) {
  std::set<std::string> evaluated;
  for (const IndexEntry& e : eval) evaluated.insert(e.scene);
  std::vector<std::string> lines;
  const int64_t shortest = 2 * static_cast<int64_t>(margin) + 1;
  for (const std::string& f : SceneFiles(folder)) {
    const H5Scene scene(f);
    if (evaluated.count(scene.name())) continue;
    if (scene.size() < shortest) {
      lines.push_back(scene.name() + ": " + std::to_string(scene.size()) +
                      " frames, too short for index_eval (at least " + std::to_string(shortest) +
                      " frames: evaluated frames start " + std::to_string(margin) +
                      " frames after a scene's start and stop " + std::to_string(margin) +
                      " before its end)");
      continue;
    }
    int64_t most = 0;
    for (const auto& candidate : EvalCandidates(scene, interval, margin))
      most = std::max(most, candidate.second);
    lines.push_back(scene.name() + ": no evaluated frame: index_eval keeps frames with at least " +
                    std::to_string(min_points) +
                    " non-ground points, and its candidates have at most " + std::to_string(most));
  }
  return lines;
}

}  // namespace teflow
