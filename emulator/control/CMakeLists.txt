# emulator/control: the HTTP/JSON control API, the scenario runner and the
# `lss-emu ctl` client (see docs/control-api.md). Everything but bus_target.cpp
# and attach.cpp needs only the ControlTarget interface (unit tests use a fake);
# those two adapt the real Bus and attach to the daemon (daemon/app.hpp).
include(web_assets.cmake)  # LSS_WEB_ASSET_SOURCES: the dashboard, embedded
add_library(lss_control STATIC
  assets.cpp
  ${LSS_WEB_ASSET_SOURCES}
  json.cpp
  actions.cpp
  api.cpp
  server.cpp
  auth.cpp
  scenario.cpp
  ctl.cpp
  bus_target.cpp
  attach.cpp
  observe_routes.cpp
  world_json.cpp
  schema_json.cpp
  event_stream.cpp
  stream_connection.cpp
)
target_include_directories(lss_control PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_control
  PUBLIC lss_version lss_bus lss_faults lss_io lss_observe nlohmann_json::nlohmann_json spdlog::spdlog Boost::headers Threads::Threads
  PRIVATE lss_toml CLI11::CLI11)
