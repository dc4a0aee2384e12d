// Transcript parser and runner (see transcript.hpp and tests/transcripts/README.md).
#include "tests/bus/transcript.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "emulator/bus/faults.hpp"
#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/servo/eeprom.hpp"

namespace lss::transcript {

namespace {

/// Default window of `<` without `within`.
constexpr TimeUs kDefaultWithinUs = 20'000;
/// After the last step, the runner waits this long for stray output.
constexpr TimeUs kTailUs = 20'000;

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::vector<std::string> split_ws(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

struct ParseError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// "1300ms", "2s", "1.25s", "955us", "0" → µs.
TimeUs parse_duration(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size() && (std::isdigit(static_cast<unsigned char>(s[i])) || s[i] == '.')) ++i;
  if (i == 0) throw ParseError("bad time \"" + s + "\"");
  double v = 0;
  try {
    v = std::stod(s.substr(0, i));
  } catch (const std::exception&) {
    throw ParseError("bad time \"" + s + "\"");
  }
  const std::string unit = s.substr(i);
  double scale;
  if (unit == "us") scale = 1;
  else if (unit == "ms") scale = 1e3;
  else if (unit == "s") scale = 1e6;
  else if (unit.empty() && v == 0) scale = 1;
  else throw ParseError("bad time unit in \"" + s + "\" (us, ms, s)");
  return static_cast<TimeUs>(v * scale + 0.5);
}

std::string unescape(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '\\' || i + 1 == s.size()) {
      out += s[i];
      continue;
    }
    const char c = s[++i];
    switch (c) {
      case 'r': out += '\r'; break;
      case 'n': out += '\n'; break;
      case 't': out += '\t'; break;
      case 's': out += ' '; break;
      case '\\': out += '\\'; break;
      case 'x': {
        if (i + 2 >= s.size()) throw ParseError("bad \\x escape");
        const std::string hex = s.substr(i + 1, 2);
        if (hex.size() != 2 || !std::isxdigit(static_cast<unsigned char>(hex[0])) ||
            !std::isxdigit(static_cast<unsigned char>(hex[1])))
          throw ParseError("bad \\x escape");
        out += static_cast<char>(std::stoi(hex, nullptr, 16));
        i += 2;
        break;
      }
      default: throw ParseError(std::string("unknown escape \\") + c);
    }
  }
  return out;
}

std::vector<std::uint8_t> parse_ids(const std::string& list) {
  std::vector<std::uint8_t> ids;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');) {
    item = trim(item);
    auto dash = item.find('-');
    int a, b;
    try {
      if (dash == std::string::npos) {
        a = b = std::stoi(item);
      } else {
        a = std::stoi(item.substr(0, dash));
        b = std::stoi(item.substr(dash + 1));
      }
    } catch (const std::exception&) {
      throw ParseError("bad servo list \"" + list + "\"");
    }
    if (a < 0 || b > 250 || a > b) throw ParseError("bad servo list \"" + list + "\"");
    for (int id = a; id <= b; ++id) ids.push_back(static_cast<std::uint8_t>(id));
  }
  if (ids.empty()) throw ParseError("empty servo list");
  return ids;
}

/// Reads trailing "after X" / "within X" clauses off the end of the words.
void take_clauses(std::vector<std::string>& w, Step& st) {
  st.within_us = kDefaultWithinUs;
  while (w.size() >= 3 && (w[w.size() - 2] == "within" || w[w.size() - 2] == "after")) {
    const TimeUs d = parse_duration(w.back());
    if (w[w.size() - 2] == "within") st.within_us = d;
    else st.after_us = d;
    w.resize(w.size() - 2);
  }
}

/// Is `bytes` a sequence of well-formed replies `*<id><LETTERS><value>\r`?
bool well_formed_replies(const std::string& bytes) {
  if (bytes.empty() || bytes.back() != '\r') return false;
  std::size_t i = 0;
  while (i < bytes.size()) {
    std::size_t end = bytes.find('\r', i);
    std::string r = bytes.substr(i, end - i);
    i = end + 1;
    if (r.size() < 3 || r[0] != '*') return false;
    std::size_t k = 1;
    while (k < r.size() && std::isdigit(static_cast<unsigned char>(r[k]))) ++k;
    if (k == 1) return false;
    const std::size_t letters = k;
    while (k < r.size() && std::isupper(static_cast<unsigned char>(r[k]))) ++k;
    if (k == letters) return false;
    for (; k < r.size(); ++k)
      if (!std::isalnum(static_cast<unsigned char>(r[k])) && r[k] != '-') return false;
  }
  return true;
}

std::string fmt_time(TimeUs us) {
  std::ostringstream o;
  o << "t=" << us << "us";
  return o.str();
}

bus::FaultSpec parse_fault(const std::string& text) {
  auto w = split_ws(text);
  if (w.empty()) throw std::invalid_argument("fault: missing kind");
  auto kind = bus::fault_kind_from_name(w[0]);
  if (!kind) throw std::invalid_argument("kind: unknown \"" + w[0] + "\"");
  bus::FaultSpec spec;
  spec.kind = *kind;
  for (std::size_t i = 1; i < w.size(); ++i) {
    auto eq = w[i].find('=');
    if (eq == std::string::npos) throw std::invalid_argument("fault: expected key=value, got \"" + w[i] + "\"");
    const std::string k = w[i].substr(0, eq), v = w[i].substr(eq + 1);
    if (k == "servo") spec.servo = static_cast<std::uint8_t>(std::stoi(v));
    else if (k == "probability") spec.probability = std::stod(v);
    else if (k == "duration") spec.duration_us = parse_duration(v);
    else if (const bus::FaultParam* p = bus::find_fault_param(bus::fault_kind_info(*kind), k)) p->set(spec, std::stod(v));
    else throw std::invalid_argument("fault: unknown key \"" + k + "\"");
  }
  return spec;
}

std::uint64_t counter_value(const bus::BusCounters& c, const std::string& name) {
  if (const bus::BusCounterRow* row = bus::find_bus_counter(name)) return c.*row->field;
  throw std::invalid_argument("unknown counter \"" + name + "\"");
}

}  // namespace

std::string escape(const std::string& bytes) {
  std::string out;
  static const char* kHex = "0123456789abcdef";
  for (unsigned char c : bytes) {
    if (c == '\r') out += "\\r";
    else if (c == '\n') out += "\\n";
    else if (c == '\\') out += "\\\\";
    else if (c >= 0x20 && c < 0x7f) out += static_cast<char>(c);
    else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

Transcript parse_text(const std::string& text, const std::filesystem::path& name) {
  Transcript t;
  t.file = name;
  std::istringstream in(text);
  std::string raw;
  int line_no = 0;
  bool in_header = true;
  TimeUs last_at = 0;
  try {
    while (std::getline(in, raw)) {
      ++line_no;
      std::string line = trim(raw);
      if (line.empty()) continue;
      if (line[0] == '#' && (line.size() == 1 || line[1] == ' ' || line[1] == '#')) {
        if (t.description.empty()) t.description = trim(line.substr(1));
        continue;
      }
      if (in_header && line[0] != '@' && line[0] != '<' && line[0] != '?') {
        auto colon = line.find(':');
        if (colon == std::string::npos) throw ParseError("expected \"key: value\" in the header");
        const std::string key = trim(line.substr(0, colon)), value = trim(line.substr(colon + 1));
        auto& s = t.setup;
        if (key == "servos") s.servo_ids = parse_ids(value);
        else if (key == "model") s.model = value;
        else if (key == "baud") s.baud = static_cast<std::uint32_t>(std::stoul(value));
        else if (key == "timing") {
          if (value == "real") s.timing = bus::Timing::Real;
          else if (value == "fast") s.timing = bus::Timing::Fast;
          else throw ParseError("timing: real or fast");
        } else if (key == "boot_delay") s.boot_delay_us = parse_duration(value);
        else if (key == "latency") s.latency_us = parse_duration(value);
        else if (key == "seed") s.seed = std::stoull(value);
        else throw ParseError("unknown header key \"" + key + "\"");
        continue;
      }
      in_header = false;
      Step st;
      st.line = line_no;
      if (line[0] == '@') {
        auto sp = line.find(' ');
        if (sp == std::string::npos) throw ParseError("@time needs a step after it");
        std::string when = line.substr(1, sp - 1);
        TimeUs at = when.size() > 0 && when[0] == '+' ? last_at + parse_duration(when.substr(1)) : parse_duration(when);
        if (at < last_at) throw ParseError("time goes backwards");
        st.at_us = last_at = at;
        line = trim(line.substr(sp + 1));
      }
      auto words = split_ws(line);
      const std::string head = words.at(0);
      if (head == ">" || head == ">>") {
        if (!st.at_us) throw ParseError("a host write needs an @time");
        std::string body = trim(line.substr(head.size()));
        st.kind = Step::Kind::Send;
        st.text = head == ">" ? unescape(body) + "\r" : unescape(body);
      } else if (head == "<*") {
        if (st.at_us) throw ParseError("an expectation has no @time: it is relative to the last @ line");
        words.erase(words.begin());
        take_clauses(words, st);
        if (words.size() != 1) throw ParseError("expected: <* PREFIX [within T]");
        st.kind = Step::Kind::ExpectPrefix;
        st.text = unescape(words[0]);
      } else if (head == "<" || head == "<<") {
        if (st.at_us) throw ParseError("an expectation has no @time: it is relative to the last @ line");
        words.erase(words.begin());
        if (words.empty()) throw ParseError("empty expectation");
        if (head == "<" && words[0] == "silence" && words.size() == 2) {
          st.kind = Step::Kind::Silence;
          st.within_us = parse_duration(words[1]);
        } else if (head == "<" && words[0] == "garbage") {
          take_clauses(words, st);
          if (words.size() != 1) throw ParseError("expected: < garbage within T");
          st.kind = Step::Kind::ExpectGarbage;
        } else {
          take_clauses(words, st);
          if (words.size() != 1) throw ParseError("an expected reply has no spaces (use \\s)");
          st.kind = Step::Kind::Expect;
          st.text = head == "<" ? unescape(words[0]) + "\r" : unescape(words[0]);
        }
      } else if (head == "?") {
        if (words.size() != 4) throw ParseError("expected: ? counter op value");
        st.kind = Step::Kind::Counter;
        st.name = words[1];
        st.op = words[2];
        if (st.op != "==" && st.op != ">=" && st.op != "<=") throw ParseError("op: == >= <=");
        st.number = std::stoll(words[3]);
        bus::BusCounters probe;
        counter_value(probe, st.name);
      } else if (head == "power" && words.size() == 3) {
        st.kind = Step::Kind::Power;
        st.number = std::stoll(words[1]);
        st.text = words[2];
        if (st.text != "on" && st.text != "off" && st.text != "cycle") throw ParseError("power: on, off or cycle");
      } else if (head == "baud" && words.size() == 2) {
        st.kind = Step::Kind::Baud;
        st.number = std::stoll(words[1]);
      } else if (head == "fault") {
        st.kind = Step::Kind::Fault;
        st.text = trim(line.substr(5));
        parse_fault(st.text);  // validate the syntax now
      } else if (head == "clear_faults" && words.size() == 1) {
        st.kind = Step::Kind::ClearFaults;
      } else if (head == "restart" && words.size() == 1) {
        st.kind = Step::Kind::Restart;
      } else if (head == "supply" && words.size() == 2) {
        st.kind = Step::Kind::Supply;
        st.number = std::stoll(words[1]);
      } else {
        throw ParseError("unknown step \"" + line + "\"");
      }
      if ((st.kind != Step::Kind::Expect && st.kind != Step::Kind::ExpectGarbage &&
           st.kind != Step::Kind::ExpectPrefix && st.kind != Step::Kind::Silence &&
           st.kind != Step::Kind::Counter) &&
          !st.at_us)
        throw ParseError("this step needs an @time");
      t.steps.push_back(std::move(st));
    }
  } catch (const std::exception& e) {
    throw std::runtime_error(name.string() + ":" + std::to_string(line_no) + ": " + e.what());
  }
  return t;
}

Transcript parse(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return parse_text(s.str(), file);
}

std::vector<std::string> host_texts(const Transcript& t) {
  std::vector<std::string> out;
  for (const auto& st : t.steps)
    if (st.kind == Step::Kind::Send) out.push_back(st.text);
  return out;
}

namespace {

class Runner {
 public:
  /// Checks the expectations under the transcript's timing.
  explicit Runner(const Transcript& t) : t_(t), timing_(t.setup.timing), check_(true), host_baud_(t.setup.baud) {
    make_bus(0);
  }
  /// Plays the host's side only, under `timing` (see play_output).
  Runner(const Transcript& t, bus::Timing timing) : t_(t), timing_(timing), check_(false), host_baud_(t.setup.baud) {
    make_bus(0);
  }

  std::string run() {
    for (const auto& st : t_.steps) {
      std::string err = step(st);
      if (err.empty()) err = bound_error_;
      if (!err.empty()) {
        std::ostringstream o;
        o << t_.file.filename().string() << ":" << st.line << ": " << err;
        return o.str();
      }
    }
    const TimeUs end = std::max({now_, cursor_, window_end_}) + kTailUs;
    advance(end);
    if (!bound_error_.empty()) return t_.file.filename().string() + ": " + bound_error_;
    if (!check_) return "";
    if (pending() > 0)
      return t_.file.filename().string() + ": unexpected output after the last step: " + describe_pending();
    return "";
  }

  /// Every byte received so far.
  std::string output() const {
    std::string s;
    for (const auto& o : out_) s += static_cast<char>(o.byte);
    return s;
  }

 private:
  void make_bus(TimeUs at) {
    bus::BusConfig cfg;
    cfg.name = "transcript";
    cfg.baud = t_.setup.baud;
    cfg.timing = timing_;
    cfg.boot_delay_us = t_.setup.boot_delay_us;
    cfg.reply_latency_us = t_.setup.latency_us;
    cfg.seed = t_.setup.seed;
    for (auto id : t_.setup.servo_ids) cfg.servos.push_back({id, t_.setup.model, 0});
    bus_.reset();
    bus_ = std::make_unique<bus::Bus>(cfg, std::make_unique<bus::KinematicPlant>(cfg.servos.size()), store_, at);
    bus_->set_output_sink([this](std::span<const std::uint8_t> bytes, TimeUs at_us) {
      for (auto b : bytes) out_.push_back({b, at_us});
    });
  }

  void advance(TimeUs t) {
    if (t <= now_) return;
    advance_bus(t);
    now_ = t;
  }

  /// bus.advance_to(t), checking the bus's promise that no byte leaves before
  /// next_output_us() (what the real-time driver relies on to sleep past events).
  void advance_bus(TimeUs t) {
    const TimeUs bound = bus_->next_output_us();
    const std::size_t before = out_.size();
    bus_->advance_to(t);
    for (std::size_t i = before; i < out_.size() && bound_error_.empty(); ++i)
      if (out_[i].at < bound)
        bound_error_ = "a byte left at " + fmt_time(out_[i].at) + ", before next_output_us() " + fmt_time(bound);
  }

  /// Runs until n bytes are pending or the deadline passes.
  bool wait_for(std::size_t n, TimeUs deadline, const std::string* expected = nullptr) {
    while (pending() < n) {
      if (expected && expected->rfind(pending_text(pending()), 0) != 0) return false;  // already differs
      if (now_ >= deadline) return false;
      TimeUs next = std::max(bus_->next_event_us(), now_ + 1);
      advance(std::min(next, deadline));
    }
    return true;
  }

  std::size_t pending() const { return out_.size() - consumed_; }

  std::string pending_text(std::size_t n) const {
    std::string s;
    for (std::size_t i = consumed_; i < consumed_ + n && i < out_.size(); ++i) s += static_cast<char>(out_[i].byte);
    return s;
  }

  std::string describe_pending() const {
    if (pending() == 0) return "(nothing)";
    std::ostringstream o;
    o << "\"" << escape(pending_text(pending())) << "\" (" << fmt_time(out_[consumed_].at) << " .. "
      << fmt_time(out_.back().at) << ")";
    return o.str();
  }

  std::string step(const Step& st) {
    if (st.at_us) {
      advance(*st.at_us);
      cursor_ = *st.at_us;
      if (check_ && pending() > 0) return "unexpected output before this step: " + describe_pending();
    }
    using K = Step::Kind;
    const bool expectation = st.kind == K::Expect || st.kind == K::ExpectPrefix || st.kind == K::ExpectGarbage ||
                             st.kind == K::Silence || st.kind == K::Counter;
    if (!check_ && expectation) {
      if (st.kind != K::Counter) window_end_ = std::max(window_end_, cursor_ + st.within_us);
      return "";
    }
    switch (st.kind) {
      case K::Send:
        bus_->host_write(std::span(reinterpret_cast<const std::uint8_t*>(st.text.data()), st.text.size()), cursor_,
                         host_baud_);
        advance_bus(cursor_);  // what is due at this very instant (Fast timing)
        return "";
      case K::Baud:
        host_baud_ = static_cast<std::uint32_t>(st.number);
        return "";
      case K::Expect: {
        const TimeUs deadline = cursor_ + st.within_us;
        const std::size_t n = st.text.size();
        const bool complete = wait_for(n, deadline, &st.text);
        const std::string so_far = pending_text(std::min(n, pending()));
        if (!complete && st.text.rfind(so_far, 0) == 0)
          return "expected \"" + escape(st.text) + "\" by " + fmt_time(deadline) + ": did not finish, output so far: " +
                 describe_pending();
        const std::string got = pending_text(n);
        if (got != st.text) {
          // Show the whole differing reply: wait for its '\r' (or the deadline).
          while (pending_text(pending()).find('\r') == std::string::npos && now_ < deadline)
            advance(std::min(std::max(bus_->next_event_us(), now_ + 1), deadline));
        }
        if (got != st.text)
          return "outputs differ: expected \"" + escape(st.text) + "\" by " + fmt_time(deadline) + ", got " +
                 describe_pending();
        const TimeUs last_at = out_[consumed_ + n - 1].at;
        if (last_at < cursor_ + st.after_us)
          return "\"" + escape(st.text) + "\" finished at " + fmt_time(last_at) + ", earlier than " +
                 fmt_time(cursor_ + st.after_us) + " (after " + std::to_string(st.after_us) + "us)";
        consumed_ += n;
        return "";
      }
      case K::ExpectPrefix: {
        const TimeUs deadline = cursor_ + st.within_us;
        // Wait for a complete reply: bytes up to a '\r'.
        auto complete = [&] {
          for (std::size_t i = consumed_; i < out_.size(); ++i)
            if (out_[i].byte == '\r') return i - consumed_ + 1;
          return std::size_t{0};
        };
        while (complete() == 0 && now_ < deadline)
          advance(std::min(std::max(bus_->next_event_us(), now_ + 1), deadline));
        const std::size_t n = complete();
        if (n == 0)
          return "expected a reply starting \"" + escape(st.text) + "\" by " + fmt_time(deadline) +
                 ": did not finish, output so far: " + describe_pending();
        const std::string got = pending_text(n);
        if (got.rfind(st.text, 0) != 0)
          return "outputs differ: expected a reply starting \"" + escape(st.text) + "\", got " + describe_pending();
        consumed_ += n;
        return "";
      }
      case K::ExpectGarbage: {
        advance(cursor_ + st.within_us);
        if (pending() == 0) return "expected garbled output by " + fmt_time(cursor_ + st.within_us) + ", got nothing";
        const std::string got = pending_text(pending());
        if (well_formed_replies(got)) return "expected garbled output, got well-formed replies " + describe_pending();
        consumed_ = out_.size();
        return "";
      }
      case K::Silence:
        advance(cursor_ + st.within_us);
        if (pending() > 0)
          return "expected silence until " + fmt_time(cursor_ + st.within_us) + ", got " + describe_pending();
        return "";
      case K::Counter: {
        const std::uint64_t v = counter_value(bus_->counters(), st.name);
        const auto want = static_cast<std::uint64_t>(st.number);
        const bool ok = st.op == "==" ? v == want : st.op == ">=" ? v >= want : v <= want;
        if (!ok)
          return "counter " + st.name + " is " + std::to_string(v) + ", expected " + st.op + " " +
                 std::to_string(want) + " at " + fmt_time(now_);
        return "";
      }
      case K::Power: {
        const auto slot = static_cast<std::size_t>(st.number);
        if (slot >= bus_->servo_count()) return "power: no slot " + std::to_string(slot);
        const auto action = st.text == "on" ? bus::PowerAction::On
                            : st.text == "off" ? bus::PowerAction::Off
                                               : bus::PowerAction::Cycle;
        bus_->power(slot, action, cursor_);
        return "";
      }
      case K::Fault:
        try {
          bus_->add_fault(parse_fault(st.text), cursor_);
        } catch (const std::invalid_argument& e) {
          return std::string("fault rejected: ") + e.what();
        }
        return "";
      case K::ClearFaults:
        bus_->clear_faults(cursor_);
        return "";
      case K::Restart:
        make_bus(cursor_);
        return "";
      case K::Supply:
        bus_->set_supply_mv(static_cast<std::int32_t>(st.number), cursor_);
        return "";
    }
    return "unhandled step";
  }

  struct OutByte {
    std::uint8_t byte;
    TimeUs at;
  };

  const Transcript& t_;
  const bus::Timing timing_;
  const bool check_;
  TimeUs window_end_ = 0;  ///< play mode: the end of the latest expectation window
  servo::MemoryEepromStore store_;
  std::unique_ptr<bus::Bus> bus_;
  std::vector<OutByte> out_;
  std::size_t consumed_ = 0;
  std::string bound_error_;  // the first byte that left before the bus's next_output_us()
  TimeUs now_ = 0;
  TimeUs cursor_ = 0;
  std::uint32_t host_baud_;
};

}  // namespace

std::string play_output(const Transcript& t, bus::Timing timing) {
  Runner r(t, timing);
  const std::string err = r.run();
  if (!err.empty()) throw std::runtime_error(err);
  return r.output();
}

std::string run(const Transcript& t) {
  try {
    Runner r(t);
    return r.run();
  } catch (const std::exception& e) {
    return t.file.filename().string() + ": exception: " + e.what();
  }
}

}  // namespace lss::transcript
