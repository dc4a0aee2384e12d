// `lss-emu ctl ...`: a command-line client of the control API (table or --json
// output), built on Beast's synchronous HTTP client. The daemon's main calls
// run_ctl when argv[1] is "ctl".
#pragma once

#include <cstdint>
#include <string>

namespace lss::control {

/// Runs the client. argv is main's (argv[1] == "ctl" is skipped) or starts at
/// "ctl". Returns the exit status: 0 ok, 1 the API refused (4xx/5xx, message on
/// stderr), 2 usage error, 3 the daemon could not be reached.
int run_ctl(int argc, char** argv);

/// A minimal HTTP exchange used by run_ctl (exposed for tests).
struct HttpReply {
  unsigned status = 0;
  std::string body;
};
/// Sends one request to `url` ("http://HOST:PORT" or "HOST:PORT") + `path`,
/// with `Authorization: Bearer <token>` when a token is given. Throws
/// std::runtime_error when the daemon cannot be reached or answers garbage.
HttpReply http_request(const std::string& url, const std::string& method, const std::string& path,
                       const std::string& body, std::uint32_t timeout_ms, const std::string& token = {});

}  // namespace lss::control
