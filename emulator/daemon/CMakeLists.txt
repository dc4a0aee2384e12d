# emulator/daemon: options (CLI11 + TOML), logging, wiring, signals; the lss-emu executable.
add_library(lss_daemon_options STATIC options.cpp)
target_include_directories(lss_daemon_options PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_daemon_options PUBLIC CLI11::CLI11 PkgConfig::TOMLPP Boost::headers)
