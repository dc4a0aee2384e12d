// The control API's bearer token: the check itself, the token file, and the
// server answering 401 to requests without it or with a wrong one (loopback).
#include <gtest/gtest.h>

#include "emulator/io/asio.hpp"

#include <filesystem>
#include <fstream>
#include <thread>

#include "emulator/control/auth.hpp"
#include "emulator/control/server.hpp"
#include "tests/control/fake_target.hpp"
#include "tests/control/http_client.hpp"
#include "tests/control/server_fixture.hpp"

namespace lss::control {
namespace {

using boost::asio::ip::tcp;
namespace fs = std::filesystem;

TEST(Auth, BearerMatchesOnlyTheExactToken) {
  EXPECT_TRUE(bearer_authorized("Bearer s3cret", "s3cret"));
  EXPECT_TRUE(bearer_authorized("bearer s3cret", "s3cret"));  // the scheme is case-insensitive
  EXPECT_FALSE(bearer_authorized("Bearer s3cre", "s3cret"));
  EXPECT_FALSE(bearer_authorized("Bearer s3crett", "s3cret"));
  EXPECT_FALSE(bearer_authorized("Bearer S3cret", "s3cret"));
  EXPECT_FALSE(bearer_authorized("Basic s3cret", "s3cret"));
  EXPECT_FALSE(bearer_authorized("s3cret", "s3cret"));
  EXPECT_FALSE(bearer_authorized("", "s3cret"));
  EXPECT_FALSE(bearer_authorized("Bearer ", "s3cret"));
}

struct TokenFile {
  fs::path path = fs::temp_directory_path() / ("lss-auth-test-" + std::to_string(::getpid()));
  explicit TokenFile(const std::string& text) { std::ofstream(path, std::ios::binary) << text; }
  ~TokenFile() { fs::remove(path); }
};

TEST(Auth, TokenFileIsOneLineOfPrintableText) {
  EXPECT_EQ(read_token_file(TokenFile("abc-123\n").path.string()), "abc-123");
  EXPECT_EQ(read_token_file(TokenFile("abc-123").path.string()), "abc-123");
  for (const char* bad : {"", "\n", "two words\n", "a\tb"}) {
    TokenFile f(bad);
    try {
      read_token_file(f.path.string());
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(f.path.string()), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find(bad[0] ? bad : "\x01"), std::string::npos) << "token text in " << e.what();
    }
  }
  EXPECT_THROW(read_token_file("/nonexistent/lss-token"), std::runtime_error);
}

struct AuthServerTest : testing::ServerFixture {
  testing::FakeTarget bus{"bus0", {1, 2}};
  Api api{{&bus}};

  void SetUp() override {
    ServerOptions opts;
    opts.token = "tok-0123456789";
    start_server(api, opts);
  }
  // One request with an optional Authorization header; the whole reply.
  std::string get(const std::string& path, const std::string& authorization) {
    std::string req = "GET " + path + " HTTP/1.1\r\nHost: x\r\nConnection: close\r\n";
    if (!authorization.empty()) req += "Authorization: " + authorization + "\r\n";
    return testing::raw_exchange(server->endpoint(), req + "\r\n");
  }
};

TEST_F(AuthServerTest, NoTokenIs401WithAChallenge) {
  std::string r = get("/v1/servos", "");
  EXPECT_EQ(r.rfind("HTTP/1.1 401", 0), 0u) << r;
  EXPECT_NE(r.find("WWW-Authenticate: Bearer"), std::string::npos) << r;
  EXPECT_EQ(r.find("tok-"), std::string::npos) << "the reply shows the token";
}

TEST_F(AuthServerTest, WrongTokenIs401) {
  EXPECT_EQ(get("/v1/servos", "Bearer tok-0123456788").rfind("HTTP/1.1 401", 0), 0u);
  EXPECT_EQ(get("/v1/servos", "Bearer tok-012345678").rfind("HTTP/1.1 401", 0), 0u);
  EXPECT_EQ(get("/v1/servos", "Basic tok-0123456789").rfind("HTTP/1.1 401", 0), 0u);
  EXPECT_TRUE(bus.log.empty());
}

TEST_F(AuthServerTest, TheTokenOpensEveryRoute) {
  EXPECT_EQ(get("/v1/health", "Bearer tok-0123456789").rfind("HTTP/1.1 200", 0), 0u);
  EXPECT_EQ(get("/v1/servos", "Bearer tok-0123456789").rfind("HTTP/1.1 200", 0), 0u);
}

}  // namespace
}  // namespace lss::control
