// The sniffer's line formats (JSON, text, parsing back) and the trace's CSV
// columns, on hand-made records: the field names and order are the contract.
#include <gtest/gtest.h>

#include "emulator/observe/sniff_record.hpp"
#include "emulator/observe/trace.hpp"

using namespace lss;
using namespace lss::observe;

namespace {

constexpr std::int64_t kWall = 1'797'292'190'123'456;  // 2026-12-14T23:49:50.123456Z

SniffRecord host_qd() {
  SniffRecord r;
  r.kind = SniffKind::Host;
  r.t_us = 12'345'678;
  r.wall_us = kWall;
  r.bus = "bus0";
  r.id = 5;
  r.cmd = "QD";
  r.raw = "#5QD\r";
  return r;
}

SniffRecord reply_qd() {
  SniffRecord r = host_qd();
  r.kind = SniffKind::Servo;
  r.t_us = 12'345'830;
  r.value = 1443;
  r.raw = "*5QD1443\r";
  r.latency_us = 152;
  return r;
}

}  // namespace

TEST(SniffJson, HostFrameHasTheDocumentedFieldsInOrder) {
  EXPECT_EQ(to_json_line(host_qd()),
            R"({"t_us": 12345678, "wall": "2026-12-14T23:49:50.123456Z", "bus": "bus0", "dir": "host", "id": 5, )"
            R"("cmd": "QD", "value": null, "raw": "#5QD\r"})");
}

TEST(SniffJson, ReplyCarriesValueAndLatency) {
  EXPECT_EQ(to_json_line(reply_qd()),
            R"({"t_us": 12345830, "wall": "2026-12-14T23:49:50.123456Z", "bus": "bus0", "dir": "servo", "id": 5, )"
            R"("cmd": "QD", "value": 1443, "raw": "*5QD1443\r", "latency_us": 152})");
}

TEST(SniffJson, RawBytesThatAreNotTextAreEscapedAsUnicode) {
  SniffRecord r = reply_qd();
  r.raw = std::string("*5\xff\"\\\x01\r", 7);
  const std::string line = to_json_line(r);
  EXPECT_NE(line.find(R"("raw": "*5\u00ff\"\\\u0001\r")"), std::string::npos) << line;
}

TEST(SniffJson, EventsNameTheirKindAndFields) {
  SniffRecord c;
  c.kind = SniffKind::Collision;
  c.t_us = 7;
  c.bus = "b";
  c.ids = {5, 6};
  EXPECT_EQ(to_json_line(c), R"({"t_us": 7, "wall": "1970-01-01T00:00:00.000000Z", "bus": "b", "event": "collision", )"
                             R"("ids": [5, 6], "noise": false})");
  SniffRecord s;
  s.kind = SniffKind::SafeMode;
  s.id = 3;
  s.reason = 3;
  EXPECT_NE(to_json_line(s).find(R"("event": "safe_mode", "id": 3, "reason": 3, "reason_text": "temperature limit"})"),
            std::string::npos);
  SniffRecord f;
  f.kind = SniffKind::Fault;
  f.id = 5;
  f.fault = "f3";
  f.fault_kind = "corrupt_reply";
  f.raw = "*5QD1\r";
  EXPECT_NE(to_json_line(f).find(R"("event": "fault", "fault": "f3", "kind": "corrupt_reply", "id": 5, "raw": "*5QD1\r"})"),
            std::string::npos);
  SniffRecord a = f;
  a.kind = SniffKind::FaultAdded;
  a.id.reset();
  EXPECT_NE(to_json_line(a).find(R"("event": "fault_added", "fault": "f3", "kind": "corrupt_reply", "id": null})"),
            std::string::npos);
}

TEST(SniffText, AlignedHumanLines) {
  EXPECT_EQ(to_text_line(host_qd()), "   12.345678 bus0 host→  #5QD");
  EXPECT_EQ(to_text_line(reply_qd()), "   12.345830 bus0 ←5     *5QD1443 (+152 us)");
  SniffRecord g;
  g.kind = SniffKind::Garbage;
  g.t_us = 1'000'000;
  g.bus = "bus0";
  g.bytes = 3;
  EXPECT_EQ(to_text_line(g), "    1.000000 bus0 **     garbage: 3 byte(s) discarded");
}

TEST(SniffParse, EveryKindRoundTripsThroughJson) {
  std::vector<SniffRecord> all = {host_qd(), reply_qd()};
  for (SniffKind k : {SniffKind::Collision, SniffKind::Garbage, SniffKind::Fault, SniffKind::FaultAdded,
                      SniffKind::FaultExpired, SniffKind::FaultRemoved, SniffKind::Power, SniffKind::Boot,
                      SniffKind::SafeMode, SniffKind::Dropped}) {
    SniffRecord r;
    r.kind = k;
    r.t_us = 42;
    r.bus = "bus1";
    r.id = 7;
    r.ids = {1, 2};
    r.noise = true;
    r.bytes = 9;
    r.fault = "f2";
    r.fault_kind = "heat";
    r.raw = "*7QT300\r";
    r.on = true;
    r.rc = true;
    r.reason = 2;
    all.push_back(r);
  }
  for (const auto& r : all) {
    const std::string line = to_json_line(r);
    auto back = parse_json_line(line);
    ASSERT_TRUE(back) << line;
    EXPECT_EQ(to_text_line(*back), to_text_line(r)) << line;
    EXPECT_EQ(to_json_line(*back).substr(line.find("\"bus\"")), line.substr(line.find("\"bus\""))) << line;
  }
}

TEST(SniffParse, RejectsWhatIsNotASnifferLine) {
  std::string err;
  EXPECT_FALSE(parse_json_line("not json", &err));
  EXPECT_FALSE(err.empty());
  EXPECT_FALSE(parse_json_line(R"({"t_us": 1, "dir": "sideways"})", &err));
  EXPECT_FALSE(parse_json_line(R"({"dir": "host"})", &err));
  EXPECT_FALSE(parse_json_line(R"({"t_us": "x", "dir": "host"})", &err));
}

TEST(SniffValue, RepliesSplitIntoLettersAndValue) {
  std::optional<std::int64_t> v;
  std::string text;
  decode_reply_value("*5QD-1443\r", "QD", v, text);
  EXPECT_EQ(v, -1443);
  decode_reply_value("*5QMSLSS-ST1\r", "QMS", v, text);
  EXPECT_FALSE(v);
  EXPECT_EQ(text, "LSS-ST1");
  decode_reply_value("*5QDT\r", "QDT", v, text);
  EXPECT_FALSE(v);
  EXPECT_EQ(text, "");
}

TEST(TraceCsv, HeaderIsTheDocumentedColumns) {
  EXPECT_EQ(trace_csv_header(),
            "t_us,bus,id,status,position_ddeg,target_ddeg,velocity_ddeg_s,duty_pct,current_ma,voltage_mv,winding_dc,"
            "case_dc,safe_reason");
}

TEST(TraceCsv, RowsLeaveAnAbsentTargetEmpty) {
  TraceRow r;
  r.t_us = 10'000;
  r.bus = "bus0";
  r.id = 5;
  r.status = 6;
  r.position_ddeg = -123;
  r.velocity_ddeg_s = 4;
  r.duty_pct = -37.46;
  r.current_ma = 210;
  r.voltage_mv = 11050;
  r.winding_dc = 312;
  r.case_dc = 281;
  EXPECT_EQ(to_csv_row(r), "10000,bus0,5,6,-123,,4,-37.5,210,11050,312,281,0");
  r.target_ddeg = 900;
  r.duty_pct = 0.04;
  EXPECT_EQ(to_csv_row(r), "10000,bus0,5,6,-123,900,4,0.0,210,11050,312,281,0");
}
