// teflow/core/static_file_server.hpp — a small HTTP/1.1 server for one folder on the loopback
// (127.0.0.1 only), for `teflow view --serve`: GET and HEAD of the folder's files, "/" is
// index.html, one thread per connection, every response closes its connection. Files are sent with
// their MIME type (text/javascript for .js, so the page's modules load); a path outside the folder
// or missing is a 404. Boost.Beast, kept out of this header.
#pragma once

#include <memory>
#include <string>

#include "teflow/core/export.hpp"

namespace teflow {

class TEFLOW_API StaticFileServer {
 public:
  /// Binds 127.0.0.1:`port` (0 = a free port the system picks; port() tells which). Throws
  /// ConfigError naming the port when it is in use or cannot be bound, and DataError when `folder`
  /// is not a folder.
  StaticFileServer(std::string folder, int port);
  ~StaticFileServer();
  StaticFileServer(const StaticFileServer&) = delete;
  StaticFileServer& operator=(const StaticFileServer&) = delete;

  int port() const;
  /// Serves until Stop() (from another thread) or the process ends.
  void Run();
  /// Makes Run() return after the request in progress.
  void Stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The MIME type the server sends for a file name ("index.html" → "text/html; charset=utf-8").
TEFLOW_API std::string MimeTypeOf(const std::string& file_name);

}  // namespace teflow
