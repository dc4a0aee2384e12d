// termios2 access (TCGETS2/TCSETS2) to read and set arbitrary baud rates on a tty.
#include "emulator/io/pty_baud.hpp"

#include <asm/termbits.h>
#include <sys/ioctl.h>

namespace lss::io {

std::optional<std::uint32_t> tty_baud(int fd) {
  struct termios2 tio {};
  if (::ioctl(fd, TCGETS2, &tio) != 0) return std::nullopt;
  return static_cast<std::uint32_t>(tio.c_ospeed);
}

bool set_tty_baud(int fd, std::uint32_t baud) {
  struct termios2 tio {};
  if (::ioctl(fd, TCGETS2, &tio) != 0) return false;
  tio.c_cflag &= ~static_cast<tcflag_t>(CBAUD | (CBAUD << IBSHIFT));
  tio.c_cflag |= BOTHER | (BOTHER << IBSHIFT);
  tio.c_ispeed = baud;
  tio.c_ospeed = baud;
  return ::ioctl(fd, TCSETS2, &tio) == 0;
}

}  // namespace lss::io
