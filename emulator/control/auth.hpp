// Who may drive the control API: a bearer token read from a file, checked on
// every request in constant time. The token never appears in a log line or a
// reply.
#pragma once

#include <string>
#include <string_view>

namespace lss::control {

/// Reads the token of --control-token-file (or of `option`, e.g. ctl's
/// --token-file): the file's text without trailing whitespace (a final
/// newline). Throws std::runtime_error naming the option and the file when it
/// cannot be read, is empty, or holds whitespace or control bytes inside.
std::string read_token_file(const std::string& path, std::string_view option = "--control-token-file");

/// True when `authorization` (the header's value) is "Bearer <token>". Takes the
/// same time for every value of the same length, whatever byte differs.
bool bearer_authorized(std::string_view authorization, std::string_view token);

}  // namespace lss::control
