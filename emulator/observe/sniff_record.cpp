// Sniffer lines: JSON written by hand (a fixed, documented field order, no
// allocation beyond the line), text lines aligned in columns, and JSON lines
// parsed back with nlohmann for `lss-emu sniff FILE`.
#include "emulator/observe/sniff_record.hpp"
#include "emulator/observe/json_bytes.hpp"
#include "protocol/printable.hpp"

#include <array>
#include <charconv>
#include <cstdio>
#include <ctime>

#include <nlohmann/json.hpp>

namespace lss::observe {
namespace {

struct KindName {
  SniffKind kind;
  std::string_view name;
};

constexpr std::array<KindName, 12> kKindNames = {{
    {SniffKind::Host, "host"},
    {SniffKind::Servo, "servo"},
    {SniffKind::Collision, "collision"},
    {SniffKind::Garbage, "garbage"},
    {SniffKind::Fault, "fault"},
    {SniffKind::FaultAdded, "fault_added"},
    {SniffKind::FaultExpired, "fault_expired"},
    {SniffKind::FaultRemoved, "fault_removed"},
    {SniffKind::Power, "power"},
    {SniffKind::Boot, "boot"},
    {SniffKind::SafeMode, "safe_mode"},
    {SniffKind::Dropped, "dropped"},
}};

bool is_frame(SniffKind k) { return k == SniffKind::Host || k == SniffKind::Servo; }

void append_int(std::string& out, std::int64_t v) {
  std::array<char, 24> buf;
  auto [p, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  out.append(buf.data(), p);
}

void field(std::string& out, std::string_view name) {
  out += ", \"";
  out += name;
  out += "\": ";
}

void json_frame_fields(std::string& out, const SniffRecord& r) {
  field(out, "id");
  if (r.id) append_int(out, *r.id); else out += "null";
  field(out, "cmd");
  append_bytes_json(out, r.cmd);
  field(out, "value");
  if (r.value) append_int(out, *r.value);
  else if (!r.value_text.empty()) append_bytes_json(out, r.value_text);
  else out += "null";
  field(out, "raw");
  append_bytes_json(out, r.raw);
  if (r.kind == SniffKind::Servo) {
    field(out, "latency_us");
    if (r.latency_us) append_int(out, *r.latency_us); else out += "null";
    if (r.broadcast_slot) {  // only on a slot answer: other reply lines keep their fields
      field(out, "broadcast_slot");
      append_int(out, *r.broadcast_slot);
    }
  }
}

void json_event_fields(std::string& out, const SniffRecord& r) {
  switch (r.kind) {
    case SniffKind::Collision:
      field(out, "ids");
      out += '[';
      for (std::size_t i = 0; i < r.ids.size(); ++i) {
        if (i) out += ", ";
        append_int(out, r.ids[i]);
      }
      out += ']';
      field(out, "noise");
      out += r.noise ? "true" : "false";
      break;
    case SniffKind::Garbage:
      field(out, "bytes");
      append_int(out, static_cast<std::int64_t>(r.bytes));
      break;
    case SniffKind::Dropped:
      field(out, "lines");
      append_int(out, static_cast<std::int64_t>(r.bytes));
      break;
    case SniffKind::Fault:
    case SniffKind::FaultAdded:
    case SniffKind::FaultExpired:
    case SniffKind::FaultRemoved:
      field(out, "fault");
      append_bytes_json(out, r.fault);
      field(out, "kind");
      append_bytes_json(out, r.fault_kind);
      field(out, "id");
      if (r.id) append_int(out, *r.id); else out += "null";
      if (r.kind == SniffKind::Fault) {
        field(out, "raw");
        append_bytes_json(out, r.raw);
      }
      break;
    case SniffKind::Power:
      field(out, "id");
      append_int(out, r.id.value_or(-1));
      field(out, "on");
      out += r.on ? "true" : "false";
      break;
    case SniffKind::Boot:
      field(out, "id");
      append_int(out, r.id.value_or(-1));
      field(out, "mode");
      out += r.rc ? "\"rc\"" : "\"serial\"";
      break;
    case SniffKind::SafeMode:
      field(out, "id");
      append_int(out, r.id.value_or(-1));
      field(out, "reason");
      append_int(out, r.reason);
      field(out, "reason_text");
      append_bytes_json(out, safe_reason_text(r.reason));
      break;
    case SniffKind::Host:
    case SniffKind::Servo:
      break;
  }
}

/// The frame as printable text (protocol::printable), without its one trailing '\r'.
std::string text_escape(std::string_view s) {
  if (!s.empty() && s.back() == '\r') s.remove_suffix(1);
  return protocol::printable(s);
}

std::string fault_target(const SniffRecord& r) {
  return r.id ? "servo " + std::to_string(*r.id) : std::string("the whole bus");
}

std::string text_body(const SniffRecord& r) {
  switch (r.kind) {
    case SniffKind::Host: return text_escape(r.raw);
    case SniffKind::Servo: {
      std::string s = text_escape(r.raw);
      if (r.latency_us) s += " (+" + std::to_string(*r.latency_us) + " us)";
      if (r.broadcast_slot) s += " [broadcast slot " + std::to_string(*r.broadcast_slot) + "]";
      return s;
    }
    case SniffKind::Collision: {
      std::string s = "collision:";
      for (int id : r.ids) s += " " + std::to_string(id);
      if (r.noise) s += " noise";
      return s;
    }
    case SniffKind::Garbage: return "garbage: " + std::to_string(r.bytes) + " byte(s) discarded";
    case SniffKind::Fault:
      return "fault " + r.fault + " " + r.fault_kind + " on servo " + std::to_string(r.id.value_or(-1)) + "'s " +
             text_escape(r.raw);
    case SniffKind::FaultAdded: return "fault " + r.fault + " " + r.fault_kind + " added on " + fault_target(r);
    case SniffKind::FaultExpired: return "fault " + r.fault + " " + r.fault_kind + " expired on " + fault_target(r);
    case SniffKind::FaultRemoved: return "fault " + r.fault + " " + r.fault_kind + " removed from " + fault_target(r);
    case SniffKind::Power: return "power: servo " + std::to_string(r.id.value_or(-1)) + (r.on ? " on" : " off");
    case SniffKind::Boot:
      return "boot: servo " + std::to_string(r.id.value_or(-1)) + (r.rc ? " up in RC mode" : " listening");
    case SniffKind::SafeMode:
      return "safe mode: servo " + std::to_string(r.id.value_or(-1)) + ", Q1 = " + std::to_string(r.reason) + " (" +
             std::string(safe_reason_text(r.reason)) + ")";
    case SniffKind::Dropped: return std::to_string(r.bytes) + " sniffer line(s) dropped (writer too slow)";
  }
  return {};
}

}  // namespace

std::string_view sniff_kind_name(SniffKind kind) {
  for (const auto& k : kKindNames)
    if (k.kind == kind) return k.name;
  return "?";
}

std::string_view safe_reason_text(std::int32_t reason) {
  switch (reason) {
    case 0: return "none";
    case 1: return "current limit";
    case 2: return "input voltage out of range";
    case 3: return "temperature limit";
    default: return "unknown";
  }
}

std::string iso8601_utc(std::int64_t wall_us) {
  std::int64_t secs = wall_us / 1'000'000;
  std::int64_t frac = wall_us % 1'000'000;
  if (frac < 0) {
    frac += 1'000'000;
    --secs;
  }
  const std::time_t t = static_cast<std::time_t>(secs);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[80];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%06dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(frac));
  return buf;
}

std::string to_json_line(const SniffRecord& r) {
  std::string out;
  out.reserve(160);
  out += "{\"t_us\": ";
  append_int(out, r.t_us);
  field(out, "wall");
  out += '"';
  out += iso8601_utc(r.wall_us);
  out += '"';
  field(out, "bus");
  append_bytes_json(out, r.bus);
  if (is_frame(r.kind)) {
    field(out, "dir");
    out += r.kind == SniffKind::Host ? "\"host\"" : "\"servo\"";
    json_frame_fields(out, r);
  } else {
    field(out, "event");
    append_bytes_json(out, sniff_kind_name(r.kind));
    json_event_fields(out, r);
  }
  out += '}';
  return out;
}

std::string to_text_line(const SniffRecord& r) {
  char t[32];
  std::snprintf(t, sizeof t, "%12.6f", static_cast<double>(r.t_us) / 1e6);
  std::string dir;
  std::size_t width = 0;  // display columns of dir (the arrows are one column, three bytes)
  if (r.kind == SniffKind::Host) {
    dir = "host→";
    width = 5;
  } else if (r.kind == SniffKind::Servo) {
    const std::string id = std::to_string(r.id.value_or(-1));
    dir = "←" + id;
    width = 1 + id.size();
  } else {
    dir = "**";
    width = 2;
  }
  while (width < 6) {
    dir += ' ';
    ++width;
  }
  return std::string(t) + " " + r.bus + " " + dir + " " + text_body(r);
}

void decode_reply_value(std::string_view text, std::string_view cmd, std::optional<std::int64_t>& value,
                        std::string& value_text) {
  value.reset();
  value_text.clear();
  if (text.empty() || text.front() != '*') return;
  std::size_t i = 1;
  while (i < text.size() && text[i] >= '0' && text[i] <= '9') ++i;
  if (text.substr(i, cmd.size()) != cmd) return;
  std::string_view rest = text.substr(i + cmd.size());
  if (!rest.empty() && rest.back() == '\r') rest.remove_suffix(1);
  if (rest.empty()) return;
  std::int64_t v = 0;
  auto [p, ec] = std::from_chars(rest.data(), rest.data() + rest.size(), v);
  if (ec == std::errc{} && p == rest.data() + rest.size()) {
    value = v;
  } else {
    value_text = std::string(rest);
  }
}

namespace {

std::optional<SniffKind> kind_of(const nlohmann::json& j) {
  std::string name;
  if (j.contains("dir")) name = j.at("dir").get<std::string>();
  else if (j.contains("event")) name = j.at("event").get<std::string>();
  for (const auto& k : kKindNames)
    if (k.name == name) return k.kind;
  return std::nullopt;
}

template <class T>
void get_if(const nlohmann::json& j, const char* key, T& out) {
  auto it = j.find(key);
  if (it != j.end() && !it->is_null()) out = it->get<T>();
}

}  // namespace

std::optional<SniffRecord> parse_json_line(std::string_view line, std::string* error) {
  try {
    const auto j = nlohmann::json::parse(line);
    if (!j.is_object() || !j.contains("t_us")) throw std::runtime_error("not a sniffer line (no t_us)");
    const auto kind = kind_of(j);
    if (!kind) throw std::runtime_error("not a sniffer line (no known dir or event)");
    SniffRecord r;
    r.kind = *kind;
    r.t_us = j.at("t_us").get<TimeUs>();
    r.bus = j.value("bus", "");
    if (auto it = j.find("id"); it != j.end() && it->is_number_integer()) r.id = it->get<int>();
    get_if(j, "cmd", r.cmd);
    if (auto it = j.find("value"); it != j.end()) {
      if (it->is_number_integer()) r.value = it->get<std::int64_t>();
      else if (it->is_string()) r.value_text = it->get<std::string>();
    }
    get_if(j, "raw", r.raw);
    if (auto it = j.find("latency_us"); it != j.end() && it->is_number_integer()) r.latency_us = it->get<TimeUs>();
    if (auto it = j.find("broadcast_slot"); it != j.end() && it->is_number_integer()) r.broadcast_slot = it->get<int>();
    get_if(j, "ids", r.ids);
    get_if(j, "noise", r.noise);
    get_if(j, r.kind == SniffKind::Dropped ? "lines" : "bytes", r.bytes);
    get_if(j, "fault", r.fault);
    if (r.kind != SniffKind::Host && r.kind != SniffKind::Servo) get_if(j, "kind", r.fault_kind);
    get_if(j, "on", r.on);
    r.rc = j.value("mode", "") == "rc";
    get_if(j, "reason", r.reason);
    return r;
  } catch (const std::exception& e) {
    if (error) *error = e.what();
    return std::nullopt;
  }
}

}  // namespace lss::observe
