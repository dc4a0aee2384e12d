// Record file encoding and checking (see record_format.hpp and docs/replay.md).
#include "emulator/observe/record_format.hpp"
#include "emulator/observe/json_bytes.hpp"

#include <array>
#include <cstdio>

namespace lss::observe {

namespace {

using Json = nlohmann::json;
using OJson = nlohmann::ordered_json;

constexpr std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}
constexpr auto kCrcTable = make_crc_table();

/// The key that names each input kind in a line (one row per kind).
struct KindKey {
  bus::InputKind kind;
  std::string_view key;
};
constexpr std::array<KindKey, 9> kKindKeys{{
    {bus::InputKind::HostWrite, "in"},
    {bus::InputKind::Power, "power"},
    {bus::InputKind::SupplyMv, "supply_mv"},
    {bus::InputKind::AmbientDc, "ambient_dc"},
    {bus::InputKind::ExternalTorque, "torque_mnm"},
    {bus::InputKind::AddFault, "add_fault"},
    {bus::InputKind::RemoveFault, "remove_fault"},
    {bus::InputKind::ClearFaults, "clear_faults"},
    {bus::InputKind::StoredRcMode, "stored_rc_mode"},
}};

std::string_view key_of(bus::InputKind kind) {
  for (const auto& kk : kKindKeys)
    if (kk.kind == kind) return kk.key;
  return "?";
}

constexpr std::array<std::string_view, 3> kPowerNames{"off", "on", "cycle"};

std::string_view power_name(bus::PowerAction a) { return kPowerNames.at(static_cast<std::size_t>(a)); }

OJson fault_json(const bus::FaultSpec& f) {
  OJson j;
  j["kind"] = std::string(bus::fault_kind_name(f.kind));
  j["servo"] = f.servo ? Json(*f.servo) : Json(nullptr);
  j["probability"] = f.probability;
  j["duration_us"] = f.duration_us ? Json(*f.duration_us) : Json(nullptr);
  j["bit_flips"] = f.bit_flips;
  j["delay_ms"] = f.delay_ms;
  j["bytes_per_s"] = f.bytes_per_s;
  j["torque_mnm"] = f.torque_mnm;
  j["watts"] = f.watts;
  j["offset_ddeg"] = f.offset_ddeg;
  j["as"] = f.as_id;
  return j;
}

std::string prefix(TimeUs t, std::size_t bus_index) {
  return "{\"t\":" + std::to_string(t) + ",\"bus\":" + std::to_string(bus_index) + ",";
}

std::span<const std::uint8_t> as_bytes(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> data, std::uint32_t crc) {
  crc = ~crc;
  for (std::uint8_t b : data) crc = kCrcTable[(crc ^ b) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

std::uint32_t crc32(std::string_view data, std::uint32_t crc) { return crc32(as_bytes(data), crc); }

std::string hex8(std::uint32_t v) {
  char buf[9];
  std::snprintf(buf, sizeof buf, "%08x", v);
  return buf;
}

std::string bytes_json(std::span<const std::uint8_t> bytes) {
  std::string s;
  append_bytes_json(s, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  return s;
}

std::optional<std::string> bytes_from_json_string(std::string_view utf8) {
  std::string out;
  for (std::size_t i = 0; i < utf8.size(); ++i) {
    const auto c = static_cast<std::uint8_t>(utf8[i]);
    if (c < 0x80) {
      out += static_cast<char>(c);
    } else if ((c & 0xE0u) == 0xC0u && i + 1 < utf8.size()) {
      const std::uint32_t cp = ((c & 0x1Fu) << 6) | (static_cast<std::uint8_t>(utf8[++i]) & 0x3Fu);
      if (cp > 0xFF) return std::nullopt;
      out += static_cast<char>(cp);
    } else {
      return std::nullopt;
    }
  }
  return out;
}

RecordError::RecordError(std::size_t offset, const std::string& what)
    : std::runtime_error(what), offset_(offset) {}

OJson header_json(const RecordHeader& h) {
  OJson j;
  j["format"] = std::string(kRecordFormat);
  j["version"] = h.version;
  j["created"] = h.created;
  j["seed"] = h.seed;
  j["options"] = h.options;
  OJson buses = OJson::array();
  for (const auto& b : h.buses) {
    OJson bj;
    bj["name"] = b.name;
    OJson ee = OJson::array();
    for (const auto& e : b.eeproms) ee.push_back({{"serial", e.serial}, {"image", e.image ? OJson(*e.image) : OJson()}});
    bj["eeproms"] = ee;
    bj["mjcf_text"] = b.mjcf_text;
    buses.push_back(bj);
  }
  j["buses"] = buses;
  return j;
}

std::string input_line_body(const bus::BusInput& in, TimeUs at_us, std::size_t bus_index) {
  std::string s = prefix(at_us, bus_index);
  s += '"';
  s += key_of(in.kind);
  s += "\":";
  switch (in.kind) {
    case bus::InputKind::HostWrite:
      s += bytes_json(in.bytes) + ",\"baud\":" + std::to_string(in.baud);
      break;
    case bus::InputKind::Power:
      s += "\"" + std::string(power_name(in.power)) + "\",\"slot\":" + std::to_string(in.slot);
      break;
    case bus::InputKind::SupplyMv:
    case bus::InputKind::AmbientDc:
      s += std::to_string(in.value);
      break;
    case bus::InputKind::ExternalTorque:
      s += Json(in.torque_mnm).dump() + ",\"slot\":" + std::to_string(in.slot);
      break;
    case bus::InputKind::AddFault:
      s += fault_json(*in.fault).dump() + ",\"id\":" + Json(std::string(in.fault_id)).dump();
      break;
    case bus::InputKind::RemoveFault:
      s += Json(std::string(in.fault_id)).dump();
      break;
    case bus::InputKind::ClearFaults:
      s += "true";
      break;
    case bus::InputKind::StoredRcMode:
      s += std::to_string(in.value) + ",\"slot\":" + std::to_string(in.slot);
      break;
  }
  s += '}';
  return s;
}

std::string output_line_body(std::span<const std::uint8_t> bytes, TimeUs at_us, std::size_t bus_index) {
  return prefix(at_us, bus_index) + "\"out\":" + bytes_json(bytes) + "}";
}

OJson event_json(const RecordEvent& e) {
  std::string body;
  if (e.output) {
    body = output_line_body(as_bytes(e.bytes), e.t_us, e.bus);
  } else {
    bus::BusInput in{.kind = e.kind,
                     .bytes = as_bytes(e.bytes),
                     .baud = e.baud,
                     .slot = e.slot,
                     .power = e.power,
                     .value = e.value,
                     .torque_mnm = e.torque_mnm,
                     .fault = &e.fault,
                     .fault_id = e.fault_id};
    body = input_line_body(in, e.t_us, e.bus);
  }
  return OJson::parse(body);
}

OJson end_json(const std::vector<RecordedEnd>& ends, std::uint64_t lines) {
  OJson buses = OJson::array();
  for (const auto& e : ends)
    buses.push_back({{"end_us", e.end_us}, {"out_bytes", e.out_bytes}, {"out_crc32", hex8(e.out_crc32)}});
  OJson j;
  j["end"] = {{"lines", lines}, {"buses", buses}};
  return j;
}

std::string seal_line(std::string_view body, std::string& chain) {
  // body is "{...}": the crc member goes before the closing brace.
  chain = hex8(crc32(body, crc32(chain)));
  std::string line(body.substr(0, body.size() - 1));
  line += ",\"crc\":\"" + chain + "\"}\n";
  return line;
}

}  // namespace lss::observe
