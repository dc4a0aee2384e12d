# Run by CMake at build time (cmake -P): writes one dashboard asset as a C++
# string literal of \xNN escapes, so the daemon serves it with no file beside it.
#   -DIN=<file> -DOUT=<generated .cpp> -DSYMBOL=<C++ name>
# The list of assets and their URLs is emulator/control/web_assets.cmake's.
if(NOT EXISTS "${IN}")
  message(FATAL_ERROR "embed_asset: ${IN} does not exist")
endif()
file(READ "${IN}" hex HEX)
string(LENGTH "${hex}" hex_chars)
math(EXPR size "${hex_chars} / 2")
string(REPEAT ".." 32 line)  # 32 bytes per source line
string(REGEX REPLACE "(${line})" "\\1\"\n  \"" hex "${hex}")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "\\\\x\\1" body "${hex}")
file(WRITE "${OUT}.tmp"
  "// Generated at build time by emulator/control/embed_asset.cmake from\n"
  "// ${IN}: do not edit.\n"
  "#include <cstddef>\n\n"
  "namespace lss::control::web_data {\n"
  "extern const char ${SYMBOL}[] =\n  \"${body}\";\n"
  "extern const std::size_t ${SYMBOL}_size = ${size};\n"
  "}  // namespace lss::control::web_data\n")
file(RENAME "${OUT}.tmp" "${OUT}")
