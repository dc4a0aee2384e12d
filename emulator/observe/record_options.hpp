// The daemon's effective Options as JSON, for the record's header: a replay
// rebuilds its buses from them and needs no config file.
#pragma once

#include <nlohmann/json.hpp>

#include "emulator/setup/options.hpp"

namespace lss::observe {

/// Every field of `opts` (after finalize()).
nlohmann::json options_to_json(const daemon::Options& opts);
/// The inverse; fields absent from `j` keep their defaults. Throws nlohmann::json::exception.
daemon::Options options_from_json(const nlohmann::json& j);

}  // namespace lss::observe
