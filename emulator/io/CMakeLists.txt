# emulator/io: Boost.Asio adapters that move bytes between the outside and a bus.
add_library(lss_io STATIC host_gate.cpp host_port.cpp pty.cpp pty_baud.cpp tcp_listener.cpp tcp.cpp rfc2217.cpp rfc2217_telnet.cpp)
target_include_directories(lss_io PUBLIC ${LSS_INCLUDE_ROOT})
target_link_libraries(lss_io PUBLIC Boost::headers spdlog::spdlog Threads::Threads util)
