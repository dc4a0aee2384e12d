// The daemon's effective Options as JSON, for the record's header: a replay
// rebuilds its buses from them and needs no config file. Which option of the
// options table (emulator/setup/options.cpp) the record keeps, and where, is one
// row per option of recorded_options(); a unit test walks the options table
// against it, so an option added there and not here fails the build's tests.
#pragma once

#include <span>
#include <string_view>

#include <nlohmann/json.hpp>

#include "emulator/setup/options.hpp"

namespace lss::observe {

/// How the record keeps one option of the options table.
struct RecordedOption {
  std::string_view key;     ///< the options table's key
  std::string_view member;  ///< the member of the header's options (a bus option: of each bus) holding it; empty: none
  std::string_view not_recorded_because;  ///< why a replay does not need it (member empty)
};
/// One row per option of the options table (daemon::option_keys()).
std::span<const RecordedOption> recorded_options();

/// Every recorded field of `opts` (after finalize()).
nlohmann::json options_to_json(const daemon::Options& opts);
/// The inverse; fields absent from `j` keep their defaults. Throws nlohmann::json::exception.
daemon::Options options_from_json(const nlohmann::json& j);

}  // namespace lss::observe
