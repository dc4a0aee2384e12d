# emulator/control: the HTTP/JSON control API, the scenario runner and the
# `lss-emu ctl` client (see docs/control-api.md).
add_library(lss_control
  json.cpp
  actions.cpp
  api.cpp
  server.cpp
  scenario.cpp
  ctl.cpp
)
target_include_directories(lss_control PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_control
  PUBLIC nlohmann_json::nlohmann_json spdlog::spdlog Boost::headers Threads::Threads
  PRIVATE PkgConfig::TOMLPP CLI11::CLI11)
