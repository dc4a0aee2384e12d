# tests/io: the RFC 2217 Telnet state machine (pure, bytes in and out) and its
# endpoint on a real loopback socket (polled, never sleeping).
lss_add_unit_test(io_rfc2217_test SOURCES rfc2217_telnet_test.cpp rfc2217_endpoint_test.cpp LIBS lss_io)
