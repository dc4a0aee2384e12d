// The embedded dashboard assets: every file of emulator/control/web/ and the
// Debian libraries, byte for byte, served by the control server with their
// Content-Type and without the token (they carry no data) while /v1 still needs it.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "emulator/control/assets.hpp"
#include "emulator/control/server.hpp"
#include "tests/control/fake_target.hpp"
#include "tests/control/http_client.hpp"
#include "tests/control/server_fixture.hpp"

namespace lss::control {
namespace {

using testing::body_of;
using testing::FakeTarget;
using testing::raw_exchange;
using testing::raw_get;

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Assets, ContentTypeByExtension) {
  EXPECT_EQ(content_type_for("/ui/index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(content_type_for("/ui/lib/three.min.js"), "text/javascript; charset=utf-8");
  EXPECT_EQ(content_type_for("/ui/style.css"), "text/css; charset=utf-8");
  EXPECT_EQ(content_type_for("/ui/icon.svg"), "image/svg+xml");
  EXPECT_EQ(content_type_for("/ui/a.b/noext"), "application/octet-stream");
}

TEST(Assets, DebianLibrariesAreEmbeddedByteForByte) {
  const std::pair<const char*, const char*> libs[] = {
      {"/ui/lib/three.min.js", "/usr/share/javascript/three/three.min.js"},
      {"/ui/lib/OrbitControls.js", "/usr/share/javascript/three/examples/js/controls/OrbitControls.js"},
      {"/ui/lib/chart.min.js", "/usr/share/javascript/chart.js/chart.min.js"},
      {"/ui/lib/dygraph.min.js", "/usr/share/javascript/dygraphs/dygraph.min.js"},
  };
  for (const auto& [url, file] : libs) {
    auto f = find_static(url);
    ASSERT_TRUE(f) << url;
    const std::string want = read_file(file);
    ASSERT_FALSE(want.empty()) << file;
    EXPECT_EQ(f->body.size(), want.size()) << url;
    EXPECT_TRUE(f->body == want) << url;
    EXPECT_EQ(f->content_type, "text/javascript; charset=utf-8");
  }
}

TEST(Assets, EveryPageFileIsServedUnderUi) {
  bool index = false;
  for (const WebAsset& a : web_assets()) {
    EXPECT_EQ(a.path.substr(0, 4), "/ui/") << a.path;
    index = index || a.path == "/ui/index.html";
  }
  EXPECT_TRUE(index);
  auto root = find_static("/");
  ASSERT_TRUE(root);
  EXPECT_EQ(root->body, find_static("/ui/index.html")->body);
  EXPECT_EQ(root->content_type, "text/html; charset=utf-8");
  EXPECT_FALSE(find_static("/ui/no-such-file.js"));
  EXPECT_TRUE(is_static_path("/"));
  EXPECT_TRUE(is_static_path("/ui/x"));
  EXPECT_FALSE(is_static_path("/v1/health"));
}

struct AssetServerTest : testing::ServerFixture {
  FakeTarget bus{"bus0", {1}};
  Api api{{&bus}};

  void SetUp() override {
    ServerOptions opts;
    opts.token = "sekrit";
    opts.static_files = find_static;
    start_server(api, opts);
  }
};

TEST_F(AssetServerTest, PageAndLibrariesNeedNoTokenButDataDoes) {
  const std::string page = raw_get(server->endpoint(), "/");
  EXPECT_EQ(page.rfind("HTTP/1.1 200", 0), 0u) << page.substr(0, 200);
  EXPECT_NE(page.find("Content-Type: text/html; charset=utf-8\r\n"), std::string::npos);
  EXPECT_NE(page.find("Cache-Control: no-cache\r\n"), std::string::npos);
  EXPECT_EQ(body_of(page), find_static("/")->body);

  const std::string three = raw_get(server->endpoint(), "/ui/lib/three.min.js?v=1");
  EXPECT_EQ(three.rfind("HTTP/1.1 200", 0), 0u);
  EXPECT_NE(three.find("Content-Type: text/javascript; charset=utf-8\r\n"), std::string::npos);
  EXPECT_EQ(body_of(three), read_file("/usr/share/javascript/three/three.min.js"));

  EXPECT_EQ(raw_get(server->endpoint(), "/ui/nope.js").rfind("HTTP/1.1 404", 0), 0u);
  EXPECT_EQ(raw_get(server->endpoint(), "/v1/health").rfind("HTTP/1.1 401", 0), 0u);
  EXPECT_EQ(raw_get(server->endpoint(), "/v1/health", "sekrit").rfind("HTTP/1.1 200", 0), 0u);
  const std::string post = raw_exchange(server->endpoint(), "POST / HTTP/1.1\r\nHost: x\r\nConnection: close\r\nContent-Length: 0\r\n\r\n");
  EXPECT_EQ(post.rfind("HTTP/1.1 405", 0), 0u);
}

TEST_F(AssetServerTest, KeepAliveServesSeveralFilesOnOneConnection) {
  const std::string two =
      "GET /ui/lib/OrbitControls.js HTTP/1.1\r\nHost: x\r\n\r\nGET / HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n";
  const std::string out = raw_exchange(server->endpoint(), two);
  EXPECT_EQ(out.rfind("HTTP/1.1 200", 0), 0u);
  EXPECT_NE(out.find("HTTP/1.1 200", 10), std::string::npos);
  EXPECT_NE(out.find("</html>"), std::string::npos);
}

}  // namespace
}  // namespace lss::control
