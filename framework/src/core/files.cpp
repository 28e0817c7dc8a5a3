#include "teflow/core/files.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include "teflow/core/number_text.hpp"

namespace teflow {

namespace fs = std::filesystem;

WriteError::WriteError(const std::string& message) : Error(message) {}
WriteError::~WriteError() = default;

namespace {

fs::path FolderOf(const std::string& path) {
  const fs::path target(path);
  return target.has_parent_path() ? target.parent_path() : fs::path(".");
}

// "12.3 MiB free in runs/x" (or why it is unknown).
std::string FreeSpace(const fs::path& folder) {
  std::error_code ec;
  const fs::space_info space = fs::space(folder, ec);
  if (ec) return "free space of " + folder.string() + " unknown: " + ec.message();
  return FixedDecimal(static_cast<double>(space.available) / (1024.0 * 1024.0), 1) +
         " MiB free in " + folder.string();
}

// The first line of an exception's message (a LibTorch error appends its backtrace).
std::string FirstLine(const char* what) {
  const std::string s(what);
  return s.substr(0, s.find('\n'));
}

std::string SystemReason() { return errno ? std::strerror(errno) : "an I/O error"; }

}  // namespace

void AtomicWrite(const std::string& path,
                 const std::function<void(const std::string& temporary)>& write) {
  const fs::path folder = FolderOf(path);
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) {
    throw WriteError(path + ": not written: cannot create its folder " + folder.string() + ": " +
                     ec.message());
  }
  const std::string tmp = path + ".tmp";
  const auto failed = [&](const std::string& cause) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    return WriteError(path + ": not written: " + cause + " (" + FreeSpace(folder) +
                      "; the previous file, if any, is unchanged)");
  };
  try {
    write(tmp);
  } catch (const WriteError& e) {
    throw failed(e.what());
  } catch (const Error&) {  // bad content, said by the writer with its own context
    fs::remove(tmp, ec);
    throw;
  } catch (const std::exception& e) {  // LibTorch, the standard library
    throw failed(FirstLine(e.what()));
  }
  fs::rename(tmp, path, ec);
  if (ec) throw failed("cannot rename " + tmp + " into place: " + ec.message());
}

void WriteBytes(const std::string& file, const std::string& bytes) {
  errno = 0;
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw WriteError("cannot create " + file + ": " + SystemReason());
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.flush();
  if (!out) throw WriteError("writing " + file + " failed: " + SystemReason());
  out.close();
  if (out.fail()) throw WriteError("closing " + file + " failed: " + SystemReason());
}

void WriteFileAtomically(const std::string& path, const std::string& bytes) {
  AtomicWrite(path, [&](const std::string& tmp) { WriteBytes(tmp, bytes); });
}

void AppendToFile(const std::string& path, const std::string& text) {
  errno = 0;
  std::ofstream out(path, std::ios::binary | std::ios::app);
  if (out) {
    out << text;
    out.flush();
    if (out) {
      out.close();
      if (!out.fail()) return;
    }
  }
  throw WriteError(path + ": appending failed: " + SystemReason() + " (" +
                   FreeSpace(FolderOf(path)) + ")");
}

bool IsWritable(const std::string& path) {
  std::error_code ec;
  const fs::perms perms = fs::status(path, ec).permissions();
  if (ec || perms == fs::perms::unknown) return false;
  const fs::perms any_write =
      fs::perms::owner_write | fs::perms::group_write | fs::perms::others_write;
  return (perms & any_write) != fs::perms::none && ::access(path.c_str(), W_OK) == 0;
}

std::string ReadFileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace teflow
