// The daemon's effective Options as JSON, for the record's header: a replay
// rebuilds its buses from them and needs no config file. Which options the
// header keeps, under which member, is no list of this file: each row of the
// options table (emulator/setup/options.cpp, daemon::option_keys()) names the
// field it records or why a replay does without it, and the writer and the
// reader below walk that table. An option added to the table is recorded and
// replayed with nothing added here.
#pragma once

#include <nlohmann/json.hpp>

#include "emulator/setup/options.hpp"

namespace lss::observe {

/// Every recorded field of `opts` (after finalize()): the top-level options'
/// members, and "buses": one object per bus with the bus options' members.
nlohmann::json options_to_json(const daemon::Options& opts);
/// The inverse; members absent from `j` keep their defaults, members no option
/// records any more (an older record's) are ignored. Throws nlohmann::json::exception.
daemon::Options options_from_json(const nlohmann::json& j);

}  // namespace lss::observe
