# protocol: the pure layer (standard library only): command table, parser, replies, Markdown.
add_library(lss_protocol STATIC
  command_table.cpp
  parser.cpp
  reply.cpp
  markdown.cpp
  printable.cpp)
target_include_directories(lss_protocol PUBLIC ${LSS_INCLUDE_ROOT})
target_compile_features(lss_protocol PUBLIC cxx_std_20)
