// A control server on its own io thread, for the control plane's tests: the
// fixture binds it for an Api, lets the test add routes, runs it, and stops it
// on its own thread at TearDown (so no test repeats the thread and work-guard
// dance).
#pragma once

#include "emulator/io/asio.hpp"

#include <functional>
#include <memory>
#include <thread>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <gtest/gtest.h>

#include "emulator/control/server.hpp"

namespace lss::control::testing {

struct ServerFixture : ::testing::Test {
  boost::asio::io_context io;
  std::unique_ptr<ControlServer> server;

  /// Binds a server for `api` with `options`, lets `add_routes` add routes, starts it and runs io.
  void start_server(Api& api, ServerOptions options, const std::function<void(ControlServer&)>& add_routes = {}) {
    server = std::make_unique<ControlServer>(io, api, std::move(options));
    if (add_routes) add_routes(*server);
    server->start();
    thread_ = std::thread([this] { io.run(); });
  }
  /// Runs `before_stop` (if set) and stops the server on the io thread, joins it, and frees the server.
  void TearDown() override {
    if (server) {
      boost::asio::post(io, [this] {
        if (before_stop) before_stop();
        server->stop();
      });
    }
    work_.reset();
    if (thread_.joinable()) thread_.join();
    server.reset();
  }

 protected:
  std::function<void()> before_stop;  ///< e.g. stop the routes' streams first

 private:
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> work_{io.get_executor()};
  std::thread thread_;
};

}  // namespace lss::control::testing
