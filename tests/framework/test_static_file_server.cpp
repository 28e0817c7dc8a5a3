// The loopback file server of `teflow view --serve`: files with their MIME types, 404 for what is
// missing or outside the folder, and a clear error for a port in use.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "teflow/core/error.hpp"
#include "teflow/core/static_file_server.hpp"

namespace fs = std::filesystem;

namespace {

// One raw HTTP/1.1 request to 127.0.0.1:port; the whole response (the server closes it).
std::string Get(int port, const std::string& target, const std::string& method = "GET") {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(s, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
    close(s);
    return "connect failed";
  }
  const std::string request =
      method + " " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
  if (send(s, request.data(), request.size(), 0) < 0) {
    close(s);
    return "send failed";
  }
  std::string response;
  char buffer[4096];
  for (ssize_t n; (n = recv(s, buffer, sizeof buffer, 0)) > 0;)
    response.append(buffer, static_cast<std::size_t>(n));
  close(s);
  return response;
}

class StaticFileServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("teflow_server_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "frames" / "0");
    std::ofstream(dir_ / "index.html") << "<!doctype html><p>hello</p>";
    std::ofstream(dir_ / "viewer.js") << "export const x = 1;";
    std::ofstream(dir_ / "frames" / "0" / "points.f32", std::ios::binary) << std::string(12, 'a');
    std::ofstream(dir_.parent_path() / "secret.txt") << "outside";
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

}  // namespace

TEST_F(StaticFileServerTest, ServesFilesWithTheirTypesAndRefusesTheRest) {
  teflow::StaticFileServer server(dir_.string(), 0);
  const int port = server.port();
  ASSERT_GT(port, 0);
  std::thread serving([&] { server.Run(); });
  const std::string index = Get(port, "/");
  EXPECT_NE(index.find("HTTP/1.1 200"), std::string::npos) << index;
  EXPECT_NE(index.find("Content-Type: text/html; charset=utf-8"), std::string::npos) << index;
  EXPECT_NE(index.find("<p>hello</p>"), std::string::npos) << index;
  const std::string js = Get(port, "/viewer.js?v=2");
  EXPECT_NE(js.find("Content-Type: text/javascript"), std::string::npos) << js;
  const std::string binary = Get(port, "/frames/0/points.f32");
  EXPECT_NE(binary.find("Content-Length: 12"), std::string::npos) << binary;
  EXPECT_NE(binary.find("application/octet-stream"), std::string::npos) << binary;
  const std::string head = Get(port, "/index.html", "HEAD");
  EXPECT_NE(head.find("HTTP/1.1 200"), std::string::npos) << head;
  EXPECT_EQ(head.find("<p>hello</p>"), std::string::npos) << head;
  EXPECT_NE(Get(port, "/missing.json").find("HTTP/1.1 404"), std::string::npos);
  const std::string outside = Get(port, "/../secret.txt");
  EXPECT_NE(outside.find("HTTP/1.1 404"), std::string::npos) << outside;
  EXPECT_EQ(outside.find("outside"), std::string::npos) << outside;
  EXPECT_NE(Get(port, "/index.html", "POST").find("HTTP/1.1 405"), std::string::npos);
  server.Stop();
  serving.join();
  fs::remove(dir_.parent_path() / "secret.txt");
}

TEST_F(StaticFileServerTest, APortInUseIsAClearError) {
  teflow::StaticFileServer first(dir_.string(), 0);
  try {
    teflow::StaticFileServer second(dir_.string(), first.port());
    FAIL() << "a second server on port " << first.port() << " was started";
  } catch (const teflow::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("--port " + std::to_string(first.port()) + ": cannot listen on 127.0.0.1:"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("in use"), std::string::npos) << what;
  }
  EXPECT_THROW(teflow::StaticFileServer((dir_ / "nope").string(), 0), teflow::DataError);
  EXPECT_THROW(teflow::StaticFileServer(dir_.string(), 70000), teflow::ConfigError);
}

TEST(MimeTypeOf, NamesTheTypesThePageNeeds) {
  EXPECT_EQ(teflow::MimeTypeOf("three.module.js"), "text/javascript; charset=utf-8");
  EXPECT_EQ(teflow::MimeTypeOf("manifest.json"), "application/json");
  EXPECT_EQ(teflow::MimeTypeOf("viewer.css"), "text/css; charset=utf-8");
  EXPECT_EQ(teflow::MimeTypeOf("cluster.i16"), "application/octet-stream");
}
