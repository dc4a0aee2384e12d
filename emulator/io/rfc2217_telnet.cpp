// The Telnet/RFC 2217 state machine of one connection (see rfc2217_telnet.hpp).
#include "emulator/io/rfc2217_telnet.hpp"

#include <string_view>

namespace lss::io::rfc2217 {
namespace {

/// Options we agree to on either side; anything else is refused.
bool supported(std::uint8_t opt) { return opt == kOptBinary || opt == kOptSga || opt == kOptComPort; }

std::uint32_t be32(std::span<const std::uint8_t> v) {
  return (std::uint32_t{v[0]} << 24) | (std::uint32_t{v[1]} << 16) | (std::uint32_t{v[2]} << 8) | v[3];
}

}  // namespace

TelnetSession::TelnetSession(std::uint32_t initial_baud) { settings_.baud = initial_baud; }

std::vector<std::uint8_t> TelnetSession::greeting() {
  std::vector<std::uint8_t> out;
  for (std::uint8_t opt : {kOptBinary, kOptSga}) {
    us_[opt] = Q::WantYes;
    send_option(kWill, opt, out);
    them_[opt] = Q::WantYes;
    send_option(kDo, opt, out);
  }
  return out;
}

std::size_t TelnetSession::feed(std::span<const std::uint8_t> in, Output& out) {
  for (std::size_t i = 0; i < in.size(); ++i) {
    const std::uint8_t b = in[i];
    switch (state_) {
      case State::Data:
        if (b == kIac) state_ = State::Iac;
        else out.data.push_back(b);
        break;
      case State::Iac:
        if (b == kIac) {
          out.data.push_back(kIac);
          state_ = State::Data;
        } else if (b == kWill || b == kWont || b == kDo || b == kDont) {
          verb_ = b;
          state_ = State::Verb;
        } else if (b == kSb) {
          sub_.clear();
          state_ = State::Sub;
        } else {
          state_ = State::Data;  // NOP, GA, AYT, a stray SE ...: nothing to do
        }
        break;
      case State::Verb:
        negotiate(verb_, b, out);
        state_ = State::Data;
        break;
      case State::Sub:
      case State::SubSkip:
        if (b == kIac) {
          state_ = state_ == State::Sub ? State::SubIac : State::SubSkipIac;
        } else if (state_ == State::Sub) {
          if (sub_.size() < kMaxSubBytes) sub_.push_back(b);
          else state_ = State::SubSkip;
        }
        break;
      case State::SubIac:
      case State::SubSkipIac: {
        const bool keep = state_ == State::SubIac;
        if (b == kIac) {
          if (keep && sub_.size() < kMaxSubBytes) {
            sub_.push_back(kIac);
            state_ = State::Sub;
          } else {
            state_ = State::SubSkip;
          }
        } else if (b == kSe) {
          state_ = State::Data;
          if (keep) subnegotiation(out);
          if (out.baud_changed) return i + 1;
        } else {
          // IAC + a command inside a subnegotiation: it was never closed; drop it and take the command.
          state_ = State::Iac;
          const std::uint8_t again[] = {b};
          feed(again, out);
        }
        break;
      }
    }
  }
  return in.size();
}

void TelnetSession::escape(std::span<const std::uint8_t> in, std::vector<std::uint8_t>& out) {
  for (std::uint8_t b : in) {
    out.push_back(b);
    if (b == kIac) out.push_back(kIac);
  }
}

void TelnetSession::negotiate(std::uint8_t verb, std::uint8_t opt, Output& out) {
  // DO/DONT are about our side, WILL/WONT about theirs. `yes`: the peer wants the option on.
  const bool ours = verb == kDo || verb == kDont;
  const bool yes = verb == kDo || verb == kWill;
  Q& q = ours ? us_[opt] : them_[opt];
  const std::uint8_t agree = ours ? kWill : kDo;
  const std::uint8_t refuse = ours ? kWont : kDont;
  if (yes) {
    switch (q) {
      case Q::No:
        if (supported(opt)) {
          q = Q::Yes;
          send_option(agree, opt, out.reply);
        } else {
          send_option(refuse, opt, out.reply);
        }
        break;
      case Q::WantYes: q = Q::Yes; break;  // the answer to our request
      case Q::Yes: break;
    }
  } else {
    switch (q) {
      case Q::Yes:
        q = Q::No;
        send_option(refuse, opt, out.reply);
        break;
      case Q::WantYes: q = Q::No; break;  // our request refused
      case Q::No: break;
    }
  }
}

void TelnetSession::subnegotiation(Output& out) {
  if (sub_.size() < 2 || sub_[0] != kOptComPort) return;  // another option's subnegotiation: not ours
  if (sub_[1] > static_cast<std::uint8_t>(Command::PurgeData)) return;
  com_port_command(static_cast<Command>(sub_[1]), std::span<const std::uint8_t>(sub_).subspan(2), out);
}

void TelnetSession::com_port_command(Command cmd, std::span<const std::uint8_t> value, Output& out) {
  auto& r = out.reply;
  const std::uint8_t v = value.empty() ? 0 : value[0];
  switch (cmd) {
    case Command::Signature:
      if (value.empty()) {  // a query; a client's own signature needs no answer
        const std::string_view sig = kSignature;
        send_sub(cmd, std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(sig.data()), sig.size()),
                 r);
      }
      break;
    case Command::SetBaudrate: {
      if (value.size() < 4) return;
      if (std::uint32_t baud = be32(value); baud != 0 && baud != settings_.baud) {
        settings_.baud = baud;
        out.baud_changed = true;
      }
      const std::uint32_t b = settings_.baud;
      const std::uint8_t now[] = {static_cast<std::uint8_t>(b >> 24), static_cast<std::uint8_t>(b >> 16),
                                  static_cast<std::uint8_t>(b >> 8), static_cast<std::uint8_t>(b)};
      send_sub(cmd, now, r);
      break;
    }
    case Command::SetDatasize:
      if (v >= 5 && v <= 8) settings_.data_bits = v;
      send_sub(cmd, settings_.data_bits, r);
      break;
    case Command::SetParity:
      if (v >= 1 && v <= 5) settings_.parity = v;
      send_sub(cmd, settings_.parity, r);
      break;
    case Command::SetStopsize:
      if (v >= 1 && v <= 3) settings_.stop_bits = v;
      send_sub(cmd, settings_.stop_bits, r);
      break;
    case Command::SetControl: set_control(v, out); break;
    case Command::NotifyLinestate: send_sub(cmd, kLineState, r); break;
    case Command::NotifyModemstate: send_sub(cmd, kModemState & modemstate_mask_, r); break;
    case Command::FlowSuspend: suspended_ = true; break;
    case Command::FlowResume: suspended_ = false; break;
    case Command::SetLinestateMask:  // the line state never changes: nothing is ever notified
      send_sub(cmd, v, r);
      break;
    case Command::SetModemstateMask:
      modemstate_mask_ = v;
      send_sub(cmd, v, r);
      break;
    case Command::PurgeData:
      if (v < 1 || v > 3) return;
      out.purge_to_client = out.purge_to_client || v == 1 || v == 3;  // 1: the server's receive buffer
      send_sub(cmd, v, r);
      break;
  }
}

void TelnetSession::set_control(std::uint8_t v, Output& out) {
  LineSettings& s = settings_;
  std::uint8_t answer = v;
  switch (v) {
    case 0: answer = s.flow; break;
    case 1: case 2: case 3: case 17: case 18: case 19: s.flow = v; break;
    case 4: answer = s.brk ? 5 : 6; break;
    case 5: case 6: s.brk = v == 5; break;
    case 7: answer = s.dtr ? 8 : 9; break;
    case 8: case 9: s.dtr = v == 8; break;
    case 10: answer = s.rts ? 11 : 12; break;
    case 11: case 12: s.rts = v == 11; break;
    case 13: answer = s.inbound_flow; break;
    case 14: case 15: case 16: s.inbound_flow = v; break;
    default: return;  // not a SET-CONTROL value: no answer
  }
  send_sub(Command::SetControl, answer, out.reply);
}

void TelnetSession::send_option(std::uint8_t verb, std::uint8_t opt, std::vector<std::uint8_t>& out) {
  // Three push_backs rather than insert({...}): g++ 12 at -O3 reports a false
  // -Wstringop-overflow on the initializer_list insert (as with GCC bug 105329).
  out.push_back(kIac);
  out.push_back(verb);
  out.push_back(opt);
}

void TelnetSession::send_sub(Command cmd, std::span<const std::uint8_t> value, std::vector<std::uint8_t>& out) {
  const auto code = static_cast<std::uint8_t>(static_cast<std::uint8_t>(cmd) + kServerOffset);
  out.insert(out.end(), {kIac, kSb, kOptComPort, code});
  escape(value, out);
  out.insert(out.end(), {kIac, kSe});
}

void TelnetSession::send_sub(Command cmd, std::uint8_t value, std::vector<std::uint8_t>& out) {
  const std::uint8_t v[] = {value};
  send_sub(cmd, v, out);
}

}  // namespace lss::io::rfc2217
