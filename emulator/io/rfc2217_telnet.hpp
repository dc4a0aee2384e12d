// The Telnet side of one RFC 2217 (COM-PORT-OPTION) connection, pure: bytes in,
// payload and replies out, no I/O and no clock. It negotiates BINARY, SGA and
// COM-PORT-OPTION (RFC 854/1143 style, one state per option and side), answers
// the client's com-port commands (SET-BAUDRATE, SET-DATASIZE, SET-PARITY,
// SET-STOPSIZE, SET-CONTROL, PURGE-DATA, NOTIFY-LINESTATE/MODEMSTATE polls, the
// masks, SIGNATURE), and undoes / applies IAC doubling. The baud the client set
// is what its bytes are heard at, as a pty's termios baud.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace lss::io::rfc2217 {

/// Telnet bytes and option numbers used here (RFC 854, 856, 858, 2217).
inline constexpr std::uint8_t kIac = 255, kDont = 254, kDo = 253, kWont = 252, kWill = 251, kSb = 250, kSe = 240;
inline constexpr std::uint8_t kOptBinary = 0, kOptEcho = 1, kOptSga = 3, kOptComPort = 44;
/// A server's answer to com-port command c is c + kServerOffset.
inline constexpr std::uint8_t kServerOffset = 100;

/// RFC 2217 com-port commands (client to server numbering).
enum class Command : std::uint8_t {
  Signature = 0, SetBaudrate = 1, SetDatasize = 2, SetParity = 3, SetStopsize = 4, SetControl = 5,
  NotifyLinestate = 6, NotifyModemstate = 7, FlowSuspend = 8, FlowResume = 9, SetLinestateMask = 10,
  SetModemstateMask = 11, PurgeData = 12,
};

/// The serial line as the client configured it (RFC 2217 value codes).
struct LineSettings {
  std::uint32_t baud = 115200;
  std::uint8_t data_bits = 8;     ///< 5..8
  std::uint8_t parity = 1;        ///< 1 none, 2 odd, 3 even, 4 mark, 5 space
  std::uint8_t stop_bits = 1;     ///< 1 one, 2 two, 3 one and a half
  std::uint8_t flow = 1;          ///< SET-CONTROL outbound flow: 1 none, 2 XON/XOFF, 3 hardware, 17..19
  std::uint8_t inbound_flow = 14; ///< 14 none, 15 XON/XOFF, 16 hardware
  bool dtr = true;
  bool rts = true;
  bool brk = false;
  friend bool operator==(const LineSettings&, const LineSettings&) = default;
};

/// What feeding client bytes produced.
struct Output {
  std::vector<std::uint8_t> data;   ///< payload for the bus (IAC IAC undone)
  std::vector<std::uint8_t> reply;  ///< Telnet bytes to send back to the client
  bool purge_to_client = false;     ///< PURGE-DATA 1 or 3: drop what is queued for the client
  bool baud_changed = false;        ///< SET-BAUDRATE changed settings().baud
};

class TelnetSession {
 public:
  /// The signature a SIGNATURE query is answered with.
  static constexpr const char* kSignature = "lss-emu";
  /// Longest subnegotiation kept; a longer one is ignored whole.
  static constexpr std::size_t kMaxSubBytes = 64;
  /// What NOTIFY-MODEMSTATE reports: CD, DSR and CTS up (a device is attached).
  static constexpr std::uint8_t kModemState = 0x80 | 0x20 | 0x10;
  /// What NOTIFY-LINESTATE reports: transmit holding and shift registers empty.
  static constexpr std::uint8_t kLineState = 0x40 | 0x20;

  /// A connection whose line starts at initial_baud (the bus baud), 8N1.
  explicit TelnetSession(std::uint32_t initial_baud);

  /// The server's opening requests: WILL/DO BINARY, WILL/DO SGA.
  std::vector<std::uint8_t> greeting();
  /// Consumes bytes the client sent, appending to `out`, and returns how many it took: all of
  /// them, or fewer when a SET-BAUDRATE changed the baud (out.baud_changed), so that the data
  /// before it and the data after it can be heard at their own bauds. Never throws on input.
  std::size_t feed(std::span<const std::uint8_t> in, Output& out);
  /// Appends `in` for the client with every IAC doubled.
  static void escape(std::span<const std::uint8_t> in, std::vector<std::uint8_t>& out);

  const LineSettings& settings() const { return settings_; }
  /// COM-PORT-OPTION agreed in the client-to-server direction (the client said WILL, we DO).
  bool com_port() const { return them_[kOptComPort] == Q::Yes; }
  /// Whether an option is on for our side (we WILL) or theirs (they WILL).
  bool ours_on(std::uint8_t opt) const { return us_[opt] == Q::Yes; }
  bool theirs_on(std::uint8_t opt) const { return them_[opt] == Q::Yes; }
  /// The client asked us to hold data (FLOWCONTROL-SUSPEND) and has not resumed.
  bool suspended() const { return suspended_; }

 private:
  // RFC 1143 states, without WANTNO and the queue bit: this side never asks to turn an option off.
  enum class Q : std::uint8_t { No, Yes, WantYes };
  enum class State : std::uint8_t { Data, Iac, Verb, Sub, SubIac, SubSkip, SubSkipIac };

  void negotiate(std::uint8_t verb, std::uint8_t opt, Output& out);
  void subnegotiation(Output& out);
  void com_port_command(Command cmd, std::span<const std::uint8_t> value, Output& out);
  void set_control(std::uint8_t v, Output& out);
  static void send_option(std::uint8_t verb, std::uint8_t opt, std::vector<std::uint8_t>& out);
  static void send_sub(Command cmd, std::span<const std::uint8_t> value, std::vector<std::uint8_t>& out);
  static void send_sub(Command cmd, std::uint8_t value, std::vector<std::uint8_t>& out);

  LineSettings settings_;
  std::array<Q, 256> us_{};    // options on our side (WILL/WONT from us, DO/DONT from them)
  std::array<Q, 256> them_{};  // options on their side
  State state_ = State::Data;
  std::uint8_t verb_ = 0;
  std::vector<std::uint8_t> sub_;
  std::uint8_t modemstate_mask_ = 255;
  bool suspended_ = false;
};

}  // namespace lss::io::rfc2217
