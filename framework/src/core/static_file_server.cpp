// The loopback file server of `teflow view --serve` (teflow/core/static_file_server.hpp).
#include "teflow/core/static_file_server.hpp"

#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <filesystem>
#include <thread>

#include "teflow/core/error.hpp"

namespace teflow {
namespace fs = std::filesystem;
namespace asio = boost::asio;
namespace http = boost::beast::http;
using tcp = asio::ip::tcp;

namespace {

// The file a request target names inside `root`, or "" when it is outside or not a file.
fs::path Resolve(const fs::path& root, std::string target) {
  target = target.substr(0, target.find_first_of("?#"));
  if (target.empty() || target.front() != '/') return {};
  if (target.back() == '/') target += "index.html";
  const fs::path relative = fs::path(target.substr(1)).lexically_normal();
  if (relative.empty() || relative.is_absolute() || *relative.begin() == "..") return {};
  const fs::path file = root / relative;
  return fs::is_regular_file(file) ? file : fs::path();
}

void Serve(tcp::socket socket, const fs::path& root) {
  boost::beast::error_code ec;
  boost::beast::flat_buffer buffer;
  http::request<http::empty_body> request;
  http::read(socket, buffer, request, ec);
  if (ec) return;
  const fs::path file = Resolve(root, std::string(request.target()));
  const bool known = request.method() == http::verb::get || request.method() == http::verb::head;
  if (!known || file.empty()) {
    http::response<http::string_body> response{
        known ? http::status::not_found : http::status::method_not_allowed, request.version()};
    response.set(http::field::content_type, "text/plain; charset=utf-8");
    response.body() =
        known ? "not found: " + std::string(request.target()) + "\n" : "only GET and HEAD\n";
    response.keep_alive(false);
    response.prepare_payload();
    http::write(socket, response, ec);
  } else {
    http::response<http::file_body> response{http::status::ok, request.version()};
    response.body().open(file.c_str(), boost::beast::file_mode::scan, ec);
    if (ec) return;
    response.set(http::field::content_type, MimeTypeOf(file.filename().string()));
    response.set(http::field::cache_control, "no-cache");
    response.keep_alive(false);
    response.prepare_payload();
    if (request.method() == http::verb::head) {
      http::response_serializer<http::file_body> serializer{response};
      http::write_header(socket, serializer, ec);
    } else {
      http::write(socket, response, ec);
    }
  }
  socket.shutdown(tcp::socket::shutdown_send, ec);
}

}  // namespace

struct StaticFileServer::Impl {
  fs::path root;
  asio::io_context io;
  tcp::acceptor acceptor{io};
  std::atomic<bool> stopping{false};
};

StaticFileServer::StaticFileServer(std::string folder, int port) : impl_(std::make_unique<Impl>()) {
  if (!fs::is_directory(folder)) throw DataError("serve: " + folder + " is not a folder");
  impl_->root = fs::absolute(folder);
  if (port < 0 || port > 65535)
    throw ConfigError("--port " + std::to_string(port) + ": a port is 0..65535 (0 = any free one)");
  boost::system::error_code ec;
  const tcp::endpoint endpoint(asio::ip::make_address("127.0.0.1"),
                               static_cast<unsigned short>(port));
  impl_->acceptor.open(endpoint.protocol(), ec);
  if (!ec) impl_->acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) impl_->acceptor.bind(endpoint, ec);
  if (!ec) impl_->acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw ConfigError("--port " + std::to_string(port) +
                      ": cannot listen on 127.0.0.1:" + std::to_string(port) + " (" + ec.message() +
                      (ec == asio::error::address_in_use ? "; another program uses it" : "") +
                      "); pick another with --port, or --port 0 for any free one");
  }
}

StaticFileServer::~StaticFileServer() = default;

int StaticFileServer::port() const { return impl_->acceptor.local_endpoint().port(); }

void StaticFileServer::Run() {
  while (!impl_->stopping) {
    tcp::socket socket(impl_->io);
    boost::system::error_code ec;
    impl_->acceptor.accept(socket, ec);
    if (impl_->stopping) break;
    if (ec) continue;
    std::thread(Serve, std::move(socket), impl_->root).detach();
  }
}

void StaticFileServer::Stop() {
  impl_->stopping = true;
  // Wake the blocking accept with one connection of our own.
  boost::system::error_code ec;
  tcp::socket wake(impl_->io);
  wake.connect(
      tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port())), ec);
}

std::string MimeTypeOf(const std::string& file_name) {
  const std::string ext = fs::path(file_name).extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json") return "application/json";
  if (ext == ".png") return "image/png";
  return "application/octet-stream";
}

}  // namespace teflow
