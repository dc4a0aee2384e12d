# Unit tests of the pure protocol layer (label "unit").
lss_add_unit_test(lss_protocol_tests
  SOURCES parser_test.cpp table_test.cpp reply_test.cpp
  LIBS lss_protocol)
