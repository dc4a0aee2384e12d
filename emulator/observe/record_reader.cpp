// Reading a record (see record_format.hpp): every line's crc is checked in
// order, then its content; the first problem is reported with the byte offset
// of the line (or of the bad JSON character) and nothing is replayed.
#include <fstream>
#include <sstream>

#include "emulator/observe/record_format.hpp"

namespace lss::observe {

namespace {

using Json = nlohmann::json;

constexpr std::string_view kCrcMember = ",\"crc\":\"";

/// One line of the file: where it starts and its text without the newline.
struct Line {
  std::size_t offset = 0;
  std::string_view text;
  std::size_t number = 0;  ///< from 1
};

class Reader {
 public:
  explicit Reader(std::string_view text) : text_(text) {}

  Record run() {
    Record rec;
    bool ended = false;
    Line line;
    while (next_line(line)) {
      if (ended) fail(line.offset, "data after the end line");
      const Json j = check_and_parse(line);
      if (line.number == 1) {
        rec.header = header_of(j, line);
        last_t_.assign(rec.header.buses.size(), 0);
      } else if (j.contains("end")) {
        rec.ends = ends_of(j, line, rec);
        ended = true;
      } else {
        rec.events.push_back(event_of(j, line, rec.header));
      }
    }
    if (line.number == 0) fail(0, "empty file, not a record");
    if (!ended) fail(text_.size(), "truncated: the record has no end line (the daemon did not stop cleanly)");
    return rec;
  }

 private:
  [[noreturn]] static void fail(std::size_t offset, const std::string& why) {
    throw RecordError(offset, "byte " + std::to_string(offset) + ": " + why);
  }

  bool next_line(Line& line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t nl = text_.find('\n', pos_);
    if (nl == std::string_view::npos) fail(pos_, "truncated: the last line has no newline");
    line.offset = pos_;
    line.text = text_.substr(pos_, nl - pos_);
    ++line.number;
    pos_ = nl + 1;
    return true;
  }

  /// Checks the crc chain, then parses the JSON.
  Json check_and_parse(const Line& line) {
    const std::string_view t = line.text;
    const std::size_t at = t.rfind(kCrcMember);
    if (at == std::string_view::npos || t.size() != at + kCrcMember.size() + 10 || t.substr(t.size() - 2) != "\"}")
      fail(line.offset, "line " + std::to_string(line.number) + " has no crc (damaged)");
    const std::string body = std::string(t.substr(0, at)) + "}";
    const std::string expect = hex8(crc32(body, crc32(chain_)));
    if (t.substr(at + kCrcMember.size(), 8) != expect)
      fail(line.offset, "line " + std::to_string(line.number) + ": crc mismatch (damaged, or a line is missing)");
    chain_ = expect;
    try {
      return Json::parse(t);
    } catch (const Json::parse_error& e) {
      fail(line.offset + (e.byte > 0 ? e.byte - 1 : 0), std::string("not JSON: ") + e.what());
    }
  }

  RecordHeader header_of(const Json& j, const Line& line) {
    RecordHeader h;
    try {
      if (j.value("format", "") != kRecordFormat) fail(line.offset, "not an lss-emu record (no \"format\": \"lss-emu-record\")");
      h.version = j.at("version").get<int>();
      if (h.version != kRecordVersion)
        fail(line.offset, "record version " + std::to_string(h.version) + "; this lss-emu reads version " +
                              std::to_string(kRecordVersion));
      h.created = j.at("created").get<std::string>();
      h.seed = j.at("seed").get<std::uint64_t>();
      h.options = j.at("options");
      for (const auto& bj : j.at("buses")) {
        RecordedBus b;
        b.name = bj.at("name").get<std::string>();
        b.mjcf_text = bj.at("mjcf_text").get<std::string>();
        for (const auto& ej : bj.at("eeproms")) {
          RecordedEeprom e;
          e.serial = ej.at("serial").get<std::uint32_t>();
          if (!ej.at("image").is_null()) e.image = ej.at("image").get<servo::EepromImage>();
          b.eeproms.push_back(std::move(e));
        }
        h.buses.push_back(std::move(b));
      }
    } catch (const Json::exception& e) {
      fail(line.offset, std::string("header: ") + e.what());
    }
    if (h.buses.empty()) fail(line.offset, "header: no bus");
    return h;
  }

  RecordEvent event_of(const Json& j, const Line& line, const RecordHeader& h) {
    RecordEvent e;
    try {
      e.t_us = j.at("t").get<TimeUs>();
      e.bus = j.at("bus").get<std::size_t>();
      if (e.bus >= h.buses.size()) fail(line.offset, "bus " + std::to_string(e.bus) + " is not in the header");
      if (e.t_us < last_t_[e.bus]) fail(line.offset, "time goes backwards on bus " + std::to_string(e.bus));
      last_t_[e.bus] = e.t_us;
      fill_event(j, e);
      if (e.slot >= h.buses[e.bus].eeproms.size()) fail(line.offset, "slot " + std::to_string(e.slot) + " out of range");
    } catch (const Json::exception& ex) {
      fail(line.offset, std::string("line ") + std::to_string(line.number) + ": " + ex.what());
    } catch (const std::invalid_argument& ex) {
      fail(line.offset, std::string("line ") + std::to_string(line.number) + ": " + ex.what());
    }
    return e;
  }

  static std::string bytes_of(const Json& v) {
    auto b = bytes_from_json_string(v.get<std::string>());
    if (!b) throw std::invalid_argument("a byte string holds a character above \\u00ff");
    return *b;
  }

  static void fill_event(const Json& j, RecordEvent& e) {
    if (j.contains("out")) {
      e.output = true;
      e.bytes = bytes_of(j["out"]);
      return;
    }
    using K = bus::InputKind;
    if (j.contains("in")) {
      e.kind = K::HostWrite;
      e.bytes = bytes_of(j["in"]);
      e.baud = j.at("baud").get<std::uint32_t>();
    } else if (j.contains("power")) {
      e.kind = K::Power;
      const auto p = j["power"].get<std::string>();
      if (p != "off" && p != "on" && p != "cycle") throw std::invalid_argument("power: " + p);
      e.power = p == "off" ? bus::PowerAction::Off : p == "on" ? bus::PowerAction::On : bus::PowerAction::Cycle;
      e.slot = j.at("slot").get<std::size_t>();
    } else if (j.contains("supply_mv")) {
      e.kind = K::SupplyMv;
      e.value = j["supply_mv"].get<std::int32_t>();
    } else if (j.contains("ambient_dc")) {
      e.kind = K::AmbientDc;
      e.value = j["ambient_dc"].get<std::int32_t>();
    } else if (j.contains("torque_mnm")) {
      e.kind = K::ExternalTorque;
      e.torque_mnm = j["torque_mnm"].get<double>();
      e.slot = j.at("slot").get<std::size_t>();
    } else if (j.contains("add_fault")) {
      e.kind = K::AddFault;
      e.fault = fault_from_json_checked(j["add_fault"]);
      e.fault_id = j.at("id").get<std::string>();
    } else if (j.contains("remove_fault")) {
      e.kind = K::RemoveFault;
      e.fault_id = j["remove_fault"].get<std::string>();
    } else if (j.contains("clear_faults")) {
      e.kind = K::ClearFaults;
    } else if (j.contains("stored_rc_mode")) {
      e.kind = K::StoredRcMode;
      e.value = j["stored_rc_mode"].get<std::int32_t>();
      e.slot = j.at("slot").get<std::size_t>();
    } else {
      throw std::invalid_argument("unknown kind of line");
    }
  }

  static bus::FaultSpec fault_from_json_checked(const Json& j) {
    bus::FaultSpec f;
    auto kind = bus::fault_kind_from_name(j.at("kind").get<std::string>());
    if (!kind) throw std::invalid_argument("unknown fault kind " + j.at("kind").dump());
    f.kind = *kind;
    if (!j.at("servo").is_null()) f.servo = j.at("servo").get<std::uint8_t>();
    f.probability = j.at("probability").get<double>();
    if (!j.at("duration_us").is_null()) f.duration_us = j.at("duration_us").get<TimeUs>();
    f.bit_flips = j.at("bit_flips").get<std::int32_t>();
    f.delay_ms = j.at("delay_ms").get<std::int32_t>();
    f.bytes_per_s = j.at("bytes_per_s").get<std::int32_t>();
    f.torque_mnm = j.at("torque_mnm").get<std::int32_t>();
    f.watts = j.at("watts").get<double>();
    f.offset_ddeg = j.at("offset_ddeg").get<std::int32_t>();
    f.as_id = j.at("as").get<std::uint8_t>();
    return f;
  }

  std::vector<RecordedEnd> ends_of(const Json& j, const Line& line, const Record& rec) {
    std::vector<RecordedEnd> ends;
    try {
      const Json& end = j.at("end");
      if (end.at("lines").get<std::uint64_t>() != line.number - 1)
        fail(line.offset, "the end line counts " + end.at("lines").dump() + " lines before it, the file has " +
                              std::to_string(line.number - 1));
      for (const auto& bj : end.at("buses")) {
        RecordedEnd e;
        e.end_us = bj.at("end_us").get<TimeUs>();
        e.out_bytes = bj.at("out_bytes").get<std::uint64_t>();
        e.out_crc32 = static_cast<std::uint32_t>(std::stoul(bj.at("out_crc32").get<std::string>(), nullptr, 16));
        ends.push_back(e);
      }
    } catch (const Json::exception& ex) {
      fail(line.offset, std::string("end line: ") + ex.what());
    } catch (const std::logic_error& ex) {
      fail(line.offset, std::string("end line: ") + ex.what());
    }
    if (ends.size() != rec.header.buses.size()) fail(line.offset, "end line: one entry per bus expected");
    for (std::size_t b = 0; b < ends.size(); ++b)
      if (ends[b].end_us < last_t_[b]) fail(line.offset, "end line: bus " + std::to_string(b) + " ends before its last event");
    return ends;
  }

  std::string_view text_;
  std::size_t pos_ = 0;
  std::string chain_;
  std::vector<TimeUs> last_t_;
};

}  // namespace

Record parse_record(std::string_view text) { return Reader(text).run(); }

Record read_record(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RecordError(0, "cannot open it");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_record(ss.str());
}

}  // namespace lss::observe
