// A pipe whose buffer is already full, for tests of a writer whose output
// stalls: the writer's first write blocks until the test reads.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cstddef>
#include <string>

namespace lss::observe::testing {

/// Opens `fds` (read end, write end) and fills the pipe through the write end,
/// which stays blocking; returns the bytes written (read them first, before the
/// writer's), or 0 when the pipe could not be made.
inline std::size_t open_full_pipe(int (&fds)[2]) {
  if (::pipe(fds) != 0) return 0;
  if (::fcntl(fds[1], F_SETFL, O_NONBLOCK) != 0) return 0;
  const std::string fill(4096, 'f');
  std::size_t filled = 0;
  for (ssize_t n; (n = ::write(fds[1], fill.data(), fill.size())) > 0;) filled += static_cast<std::size_t>(n);
  if (::fcntl(fds[1], F_SETFL, 0) != 0) return 0;
  return filled;
}

}  // namespace lss::observe::testing
