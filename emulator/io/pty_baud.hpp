// Reading the baud rate a host has set on a tty, including rates without a Bxxx
// constant (pyserial sets 250000 through TCSETS2/BOTHER). Kept apart because
// <asm/termbits.h> and <termios.h> cannot share a translation unit.
#pragma once

#include <cstdint>
#include <optional>

namespace lss::io {

/// The output baud of the tty open on fd (termios2 c_ospeed), or nullopt on error.
std::optional<std::uint32_t> tty_baud(int fd);

/// Sets input and output baud of the tty open on fd to any rate (BOTHER). False on error.
bool set_tty_baud(int fd, std::uint32_t baud);

}  // namespace lss::io
