// The control API's routes, independent of the network: a request (method,
// target, body) in, a status and a JSON body out. server.hpp moves the bytes;
// unit tests call handle() directly in virtual time.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "emulator/control/json.hpp"
#include "emulator/version.hpp"
#include "emulator/control/target.hpp"

namespace lss::control {

/// A response of the API: HTTP status, JSON body, and for 405 the methods allowed.
struct ApiResponse {
  unsigned status = 200;
  Json body;
  std::string allow;  ///< "GET, POST" on 405, else empty
};

/// Routes under /v1/ (see docs/control-api.md). The first target is the default
/// bus; /v1/buses/{name}/... picks another one.
class Api {
 public:
  /// Targets must outlive the Api; at least one.
  explicit Api(std::vector<ControlTarget*> targets, std::string version = std::string(kVersion));

  /// Handles one request. Never throws: every failure is a 4xx/5xx response.
  ApiResponse handle(std::string_view method, std::string_view target, std::string_view body);

 private:
  ApiResponse route(std::string_view method, std::string_view path, std::string_view body);
  ApiResponse route_bus(ControlTarget& bus, std::string_view method, const std::vector<std::string_view>& parts,
                        std::size_t first, std::string_view body);

  std::vector<ControlTarget*> targets_;
  std::string_view target_;  ///< the request being handled, with its query ("/v1/servos?brief=1"); valid during handle()
  std::string version_;
};

}  // namespace lss::control
