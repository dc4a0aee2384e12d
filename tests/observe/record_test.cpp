// The record file: byte strings and CRC-32 as documented, a session recorded
// from a bus reads back as the same events, and a damaged, cut, reordered or
// truncated record is refused with the byte offset of the first bad line.
#include "emulator/observe/record_format.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/observe/recorder.hpp"
#include "emulator/servo/eeprom.hpp"

namespace lss::observe {
namespace {

std::span<const std::uint8_t> bytes_of(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(RecordFormat, Crc32IsZlibs) {
  EXPECT_EQ(crc32(std::string_view("123456789")), 0xCBF43926u);
  // Continuing is the CRC of the concatenation (zlib.crc32(b, zlib.crc32(a))).
  EXPECT_EQ(crc32(std::string_view("56789"), crc32(std::string_view("1234"))), 0xCBF43926u);
  EXPECT_EQ(hex8(0xCBF43926u), "cbf43926");
}

TEST(RecordFormat, EveryByteValueRoundTripsThroughAsciiJson) {
  std::string all;
  for (int b = 0; b < 256; ++b) all += static_cast<char>(b);
  const std::string lit = bytes_json(bytes_of(all));
  for (char c : lit) EXPECT_TRUE(c >= 0x20 && c < 0x7F) << int(c);
  auto back = bytes_from_json_string(nlohmann::json::parse(lit).get<std::string>());
  ASSERT_TRUE(back);
  EXPECT_EQ(*back, all);
  EXPECT_EQ(bytes_json(bytes_of("#5QD\r")), "\"#5QD\\r\"");
  EXPECT_FALSE(bytes_from_json_string("\xe2\x82\xac"));  // U+20AC is not a byte
}

/// A short session on a kinematic bus, recorded to a temporary file.
class RecordFile : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (std::filesystem::temp_directory_path() / ("lss-record-test-" + std::to_string(::getpid()) + ".rec")).string();
    bus::BusConfig cfg;
    cfg.timing = bus::Timing::Real;
    cfg.boot_delay_us = 1000;
    cfg.servos = {{1, "LSS-ST1", 0}, {2, "LSS-ST1", 0}};
    bus_ = std::make_unique<bus::Bus>(cfg, std::make_unique<bus::KinematicPlant>(2), store_, 0);
    Recorder rec(path_);
    rec.add_bus(*bus_, RecordedBus{"bus0", {{bus::derive_serial("bus0", 0), std::nullopt},
                                            {bus::derive_serial("bus0", 1), servo::EepromImage{{"led", 3}}}}, ""});
    rec.start(nlohmann::json{{"seed", 7}}, 7, "2026-01-01T00:00:00Z");
    bus_->host_write(bytes_of("#1QD\r#254QD\r"), 10'000, 115200);
    bus::FaultSpec drop;
    drop.kind = bus::FaultKind::DropReply;
    drop.servo = 2;
    drop.probability = 0.25;
    bus_->add_fault(drop, 20'000);
    bus_->power(1, bus::PowerAction::Cycle, 30'000);
    bus_->set_supply_mv(6500, 40'000);
    bus_->set_external_torque_mnm(0, 12.5, 41'000);
    bus_->set_stored_rc_mode(0, 1, 42'000);
    bus_->remove_fault("f1", 50'000);
    bus_->clear_faults(60'000);
    bus_->advance_to(100'000);
    out_bytes_ = rec.out_bytes(0);
    EXPECT_EQ(rec.finish(), "");
    text_ = slurp(path_);
  }
  void TearDown() override { std::filesystem::remove(path_); }

  /// Offsets of the start of each line.
  std::vector<std::size_t> line_starts() const {
    std::vector<std::size_t> v{0};
    for (std::size_t i = 0; i + 1 < text_.size(); ++i)
      if (text_[i] == '\n') v.push_back(i + 1);
    return v;
  }

  std::size_t refused_at(const std::string& text) {
    try {
      parse_record(text);
    } catch (const RecordError& e) {
      EXPECT_NE(std::string(e.what()).find("byte " + std::to_string(e.offset())), std::string::npos) << e.what();
      return e.offset();
    }
    ADD_FAILURE() << "accepted";
    return SIZE_MAX;
  }

  servo::MemoryEepromStore store_;
  std::unique_ptr<bus::Bus> bus_;
  std::string path_;
  std::string text_;
  std::uint64_t out_bytes_ = 0;
};

TEST_F(RecordFile, ReadsBackWhatTheBusTook) {
  const Record r = parse_record(text_);
  EXPECT_EQ(r.header.seed, 7u);
  ASSERT_EQ(r.header.buses.size(), 1u);
  EXPECT_FALSE(r.header.buses[0].eeproms[0].image);
  EXPECT_EQ(r.header.buses[0].eeproms[1].image->at("led"), 3);
  std::vector<const RecordEvent*> in;
  std::string out;
  for (const auto& e : r.events) {
    if (e.output) out += e.bytes;
    else in.push_back(&e);
  }
  ASSERT_EQ(in.size(), 8u);
  EXPECT_EQ(in[0]->kind, bus::InputKind::HostWrite);
  EXPECT_EQ(in[0]->bytes, "#1QD\r#254QD\r");
  EXPECT_EQ(in[0]->t_us, 10'000);
  EXPECT_EQ(in[0]->baud, 115200u);
  EXPECT_EQ(in[1]->kind, bus::InputKind::AddFault);
  EXPECT_EQ(in[1]->fault.kind, bus::FaultKind::DropReply);
  EXPECT_EQ(in[1]->fault.probability, 0.25);
  EXPECT_EQ(in[1]->fault_id, "f1");
  EXPECT_EQ(in[2]->kind, bus::InputKind::Power);
  EXPECT_EQ(in[2]->power, bus::PowerAction::Cycle);
  EXPECT_EQ(in[2]->slot, 1u);
  EXPECT_EQ(in[3]->value, 6500);
  EXPECT_EQ(in[4]->torque_mnm, 12.5);
  EXPECT_EQ(in[5]->kind, bus::InputKind::StoredRcMode);
  EXPECT_EQ(in[6]->fault_id, "f1");
  EXPECT_EQ(in[7]->kind, bus::InputKind::ClearFaults);
  EXPECT_FALSE(out.empty());
  ASSERT_EQ(r.ends.size(), 1u);
  EXPECT_EQ(r.ends[0].end_us, 100'000);
  EXPECT_EQ(r.ends[0].out_bytes, out.size());
  EXPECT_EQ(r.ends[0].out_bytes, out_bytes_);
  EXPECT_EQ(r.ends[0].out_crc32, crc32(out));
}

TEST_F(RecordFile, AChangedByteIsRefusedAtItsLine) {
  const auto starts = line_starts();
  ASSERT_GT(starts.size(), 4u);
  for (std::size_t l : {std::size_t{0}, std::size_t{2}, starts.size() - 1}) {
    std::string bad = text_;
    const std::size_t at = starts[l] + 8;
    bad[at] = bad[at] == '1' ? '2' : '1';
    EXPECT_EQ(refused_at(bad), starts[l]) << "line " << l;
  }
}

TEST_F(RecordFile, AMissingOrMovedLineIsRefusedWhereTheChainBreaks) {
  const auto starts = line_starts();
  // Line 2 removed: line 3 now follows line 1, and its crc does not chain.
  std::string cut = text_.substr(0, starts[2]) + text_.substr(starts[3]);
  EXPECT_EQ(refused_at(cut), starts[2]);
  // Lines 2 and 3 swapped.
  std::string l2 = text_.substr(starts[2], starts[3] - starts[2]);
  std::string l3 = text_.substr(starts[3], starts[4] - starts[3]);
  std::string swapped = text_.substr(0, starts[2]) + l3 + l2 + text_.substr(starts[4]);
  EXPECT_EQ(refused_at(swapped), starts[2]);
}

TEST_F(RecordFile, ATruncatedRecordIsRefusedAtItsEnd) {
  const auto starts = line_starts();
  // Cut in the middle of a line: that line is incomplete.
  EXPECT_EQ(refused_at(text_.substr(0, starts[3] + 5)), starts[3]);
  // Cut at a line boundary: no end line.
  EXPECT_EQ(refused_at(text_.substr(0, starts[3])), starts[3]);
  EXPECT_EQ(refused_at(""), 0u);
  // Something after the end line.
  EXPECT_EQ(refused_at(text_ + text_.substr(starts[1], starts[2] - starts[1])), text_.size());
  EXPECT_EQ(refused_at("not a record\n"), 0u);
}

TEST_F(RecordFile, ReadRecordNamesAnUnreadableFile) {
  try {
    read_record(path_ + ".absent");
    FAIL();
  } catch (const RecordError& e) {
    EXPECT_EQ(e.offset(), 0u);
  }
  EXPECT_NO_THROW(read_record(path_));
}

}  // namespace
}  // namespace lss::observe
