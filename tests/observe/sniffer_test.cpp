// The sniffer's lines for what a bus does, in virtual time (KinematicPlant):
// a query and its reply, a collision, a fault acting on a reply, boots, power,
// safe mode, garbage; and that a bus nobody sniffs has no observer.
#include "emulator/observe/sniffer.hpp"

#include <gtest/gtest.h>

#include "emulator/bus/kinematic_plant.hpp"
#include "emulator/servo/eeprom_store.hpp"

using namespace lss;
using namespace lss::observe;

namespace {

constexpr TimeUs kBooted = 1'300'000;
constexpr std::int64_t kEpochUs = 1'797'292'190'000'000;  // 2026-12-14T23:49:50Z

class Rig {
 public:
  explicit Rig(std::vector<std::uint8_t> ids) {
    for (auto id : ids) cfg.servos.push_back({id, "LSS-ST1", 0});
    bus = std::make_unique<bus::Bus>(cfg, std::make_unique<bus::KinematicPlant>(cfg.servos.size()), store, 0);
    sniffer = std::make_unique<Sniffer>(*bus, [](TimeUs t) { return kEpochUs + t; });
    handle = sniffer->subscribe([this](const SniffRecord& r) { lines.push_back(to_json_line(r)); });
  }
  void send(const std::string& s, TimeUs at) {
    bus->host_write(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), at, 115200);
  }
  /// The lines containing `needle`.
  std::vector<std::string> with(const std::string& needle) const {
    std::vector<std::string> out;
    for (const auto& l : lines)
      if (l.find(needle) != std::string::npos) out.push_back(l);
    return out;
  }
  bus::BusConfig cfg;
  servo::MemoryEepromStore store;
  std::unique_ptr<bus::Bus> bus;
  std::unique_ptr<Sniffer> sniffer;
  std::uint64_t handle = 0;
  std::vector<std::string> lines;
};

}  // namespace

TEST(SnifferLines, BootThenQueryAndReplyWithLatency) {
  Rig r({5});
  r.send("#5QD\r", kBooted);
  r.bus->advance_to(kBooted + 5000);
  // The power-on of the bus's construction, the boot, the query and its reply: 5
  // bytes at 115200 (434 µs); the reply starts after the 150 µs firmware latency.
  ASSERT_EQ(r.lines.size(), 4u);
  EXPECT_EQ(r.lines[0], R"({"t_us": 0, "wall": "2026-12-14T23:49:50.000000Z", "bus": "bus0", "event": "power", )"
                        R"("id": 5, "on": true})");
  r.lines.erase(r.lines.begin());
  EXPECT_EQ(r.lines[0], R"({"t_us": 1250000, "wall": "2026-12-14T23:49:51.250000Z", "bus": "bus0", "event": "boot", )"
                        R"("id": 5, "mode": "serial"})");
  EXPECT_EQ(r.lines[1], R"({"t_us": 1300435, "wall": "2026-12-14T23:49:51.300435Z", "bus": "bus0", "dir": "host", )"
                        R"("id": 5, "cmd": "QD", "value": null, "raw": "#5QD\r"})");
  EXPECT_EQ(r.lines[2], R"({"t_us": 1300585, "wall": "2026-12-14T23:49:51.300585Z", "bus": "bus0", "dir": "servo", )"
                        R"("id": 5, "cmd": "QD", "value": 0, "raw": "*5QD0\r", "latency_us": 150})");
}

TEST(SnifferLines, SlotAnswersCarryTheirBroadcastSlot) {
  Rig r({1, 2});
  r.send("#254SLOTCOUNT2#2SLOT0#1SLOT1\r", kBooted);
  r.send("#254QD\r", kBooted + 10'000);
  r.send("#1QD\r", kBooted + 20'000);
  r.bus->advance_to(kBooted + 30'000);
  const auto servos = r.with(R"("dir": "servo")");
  ASSERT_EQ(servos.size(), 3u);
  // Slot order, not bus order: servo 2 (slot 0) first, then servo 1 (slot 1) after 6 bytes + the latency.
  EXPECT_NE(servos[0].find(R"("id": 2, "cmd": "QD", "value": 0, "raw": "*2QD0\r", "latency_us": 150, "broadcast_slot": 0})"),
            std::string::npos) << servos[0];
  EXPECT_NE(servos[1].find(R"("id": 1, "cmd": "QD", "value": 0, "raw": "*1QD0\r", "latency_us": 821, "broadcast_slot": 1})"),
            std::string::npos) << servos[1];
  // A reply to its own ID is no slot answer: no broadcast_slot field.
  EXPECT_EQ(servos[2].find("broadcast_slot"), std::string::npos) << servos[2];
  SniffRecord rec;
  rec.kind = SniffKind::Servo;
  rec.raw = "*1QD0\r";
  rec.latency_us = 821;
  rec.broadcast_slot = 1;
  EXPECT_NE(to_text_line(rec).find("*1QD0 (+821 us) [broadcast slot 1]"), std::string::npos) << to_text_line(rec);
  const auto back = parse_json_line(servos[1]);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->broadcast_slot, 1);
}

TEST(SnifferLines, SloppyGroupLinesKeepEachFramesRawBytes) {
  Rig r({0, 5});
  r.send("#0qd#5 QD\r", kBooted);
  r.bus->advance_to(kBooted + 10'000);
  const auto hosts = r.with(R"("dir": "host")");
  ASSERT_EQ(hosts.size(), 2u);
  EXPECT_NE(hosts[0].find(R"("id": 0, "cmd": "QD", "value": null, "raw": "#0qd"})"), std::string::npos) << hosts[0];
  EXPECT_NE(hosts[1].find(R"("id": 5, "cmd": "QD", "value": null, "raw": "#5 QD\r"})"), std::string::npos) << hosts[1];
}

TEST(SnifferLines, ActionsCarryTheirValue) {
  Rig r({5});
  r.send("#5D900T500\r", kBooted);
  r.bus->advance_to(kBooted + 5000);
  const auto hosts = r.with(R"("dir": "host")");
  ASSERT_EQ(hosts.size(), 1u);
  EXPECT_NE(hosts[0].find(R"("cmd": "D", "value": 900, "raw": "#5D900T500\r")"), std::string::npos) << hosts[0];
}

TEST(SnifferLines, ACollisionNamesBothServos) {
  Rig r({5, 6});
  r.send("#254QID\r", kBooted);
  r.bus->advance_to(kBooted + 10'000);
  const auto c = r.with(R"("event": "collision")");
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NE(c[0].find(R"("ids": [5, 6], "noise": false)"), std::string::npos) << c[0];
  EXPECT_EQ(r.with(R"("dir": "servo")").size(), 2u) << "each reply as its servo sent it";
}

TEST(SnifferLines, AFaultIsAnnouncedAddedAppliedAndExpired) {
  Rig r({5});
  bus::FaultSpec spec;
  spec.kind = bus::FaultKind::DropReply;
  spec.servo = 5;
  spec.duration_us = 100'000;
  r.bus->add_fault(spec, kBooted);
  r.send("#5QD\r", kBooted);
  r.bus->advance_to(kBooted + 200'000);
  EXPECT_EQ(r.with(R"("event": "fault_added", "fault": "f1", "kind": "drop_reply", "id": 5})").size(), 1u);
  const auto applied = r.with(R"("event": "fault", "fault": "f1", "kind": "drop_reply", "id": 5, "raw": "*5QD0\r"})");
  ASSERT_EQ(applied.size(), 1u);
  EXPECT_EQ(r.with(R"("dir": "servo")").size(), 0u) << "a dropped reply never crosses the wire";
  const auto expired = r.with(R"("event": "fault_expired", "fault": "f1")");
  ASSERT_EQ(expired.size(), 1u);
  EXPECT_NE(expired[0].find(R"("t_us": 1400000,)"), std::string::npos) << expired[0];
}

TEST(SnifferLines, ACorruptedReplyShowsWhatWentOnTheWire) {
  Rig r({5});
  bus::FaultSpec spec;
  spec.kind = bus::FaultKind::CorruptReply;
  spec.bit_flips = 3;
  r.bus->add_fault(spec, kBooted);
  r.send("#5QD\r", kBooted);
  r.bus->advance_to(kBooted + 10'000);
  EXPECT_EQ(r.with(R"("event": "fault", "fault": "f1", "kind": "corrupt_reply", "id": 5, "raw": "*5QD0\r"})").size(), 1u);
  const auto replies = r.with(R"("dir": "servo")");
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_NE(replies[0].find(R"("cmd": "QD", "value": 0,)"), std::string::npos) << "cmd and value as meant";
  EXPECT_EQ(replies[0].find(R"("raw": "*5QD0\r")"), std::string::npos) << "raw as sent: " << replies[0];
}

TEST(SnifferLines, PowerCycleAndGarbage) {
  Rig r({5});
  r.bus->power(0, bus::PowerAction::Cycle, kBooted);
  r.bus->advance_to(kBooted + 1'300'000);
  EXPECT_EQ(r.with(R"("event": "power", "id": 5, "on": false})").size(), 1u);
  EXPECT_EQ(r.with(R"("event": "power", "id": 5, "on": true})").size(), 2u);  // construction, cycle
  EXPECT_EQ(r.with(R"("event": "boot")").size(), 2u);
  r.lines.clear();
  r.send("xyz#5QD\r", 3'000'000);
  r.bus->advance_to(3'100'000);
  const auto g = r.with(R"("event": "garbage")");
  ASSERT_EQ(g.size(), 1u) << "one run, announced when the '#' showed it ended";
  EXPECT_NE(g[0].find(R"("bytes": 3})"), std::string::npos) << g[0];
  EXPECT_EQ(r.with(R"("raw": "#5QD\r"})").size(), 1u);
}

TEST(SnifferLines, ThePowerOnsOfConstructionAreSniffedLikeAnyOther) {
  Rig r({3, 5, 9});
  const auto ons = r.with(R"("event": "power")");
  ASSERT_EQ(ons.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(ons[i], R"({"t_us": 0, "wall": "2026-12-14T23:49:50.000000Z", "bus": "bus0", "event": "power", "id": )" +
                          std::to_string(std::vector<int>{3, 5, 9}[i]) + R"(, "on": true})");
  }
  // An observer that joins once time has moved did not miss them and hears none.
  r.bus->advance_to(1000);
  Sniffer late(*r.bus, [](TimeUs t) { return kEpochUs + t; });
  std::vector<std::string> late_lines;
  late.subscribe([&](const SniffRecord& x) { late_lines.push_back(to_json_line(x)); });
  r.bus->advance_to(kBooted);
  EXPECT_EQ(late_lines.size(), 3u);  // the three boots only
  for (const auto& l : late_lines) EXPECT_NE(l.find(R"("event": "boot")"), std::string::npos) << l;
}

TEST(SnifferLines, TrailingGarbageIsAnnouncedWhenTheLineFallsIdle) {
  Rig r({5});
  r.send("\x01\x02", kBooted);
  r.bus->advance_to(kBooted + 5000);
  const auto g = r.with(R"("event": "garbage")");
  ASSERT_EQ(g.size(), 1u);
  EXPECT_NE(g[0].find(R"("bytes": 2})"), std::string::npos) << g[0];
}

TEST(SnifferLines, NobodySubscribedMeansNoObserverOnTheBus) {
  Rig r({5});
  r.sniffer->unsubscribe(r.handle);
  r.lines.clear();  // the power-on of construction
  EXPECT_EQ(r.sniffer->subscriber_count(), 0u);
  r.send("#5QD\r", kBooted);
  r.bus->advance_to(kBooted + 5000);
  EXPECT_EQ(r.lines.size(), 0u);
  r.handle = r.sniffer->subscribe([&](const SniffRecord& x) { r.lines.push_back(to_text_line(x)); });
  r.send("#5QD\r", kBooted + 5000);
  r.bus->advance_to(kBooted + 10'000);
  ASSERT_EQ(r.lines.size(), 2u);
  EXPECT_EQ(r.lines[0], "    1.305435 bus0 host→  #5QD");
  EXPECT_EQ(r.lines[1], "    1.305585 bus0 ←5     *5QD0 (+150 us)");
}

TEST(SnifferLines, SafeModeEntryWithItsReason) {
  Rig r({5});
  r.bus->advance_to(kBooted);
  r.bus->set_supply_mv(4000, kBooted);  // below the voltage range: Q1 = 2
  r.bus->advance_to(kBooted + 2'000'000);
  const auto s = r.with(R"("event": "safe_mode")");
  ASSERT_EQ(s.size(), 1u) << "announced once, at the period it tripped";
  EXPECT_NE(s[0].find(R"("id": 5, "reason": 2, "reason_text": "input voltage out of range"})"), std::string::npos) << s[0];
}

namespace {
/// Wants only boots; unsubscribes the sniffer from inside its own hook.
struct BootOnly : bus::BusObserver {
  int boots = 0, frames = 0;
  std::function<void()> on_first_boot;
  bus::EventMask events() const override { return bus::kBootEvents; }
  void on_boot(const bus::BootEvent&) override {
    if (boots++ == 0 && on_first_boot) on_first_boot();
  }
  void on_frame(const bus::FrameEvent&) override { ++frames; }
};
}  // namespace

TEST(BusObservers, GetOnlyTheKindsTheyWantAndMayLeaveFromInsideAHook) {
  Rig r({5, 6});
  BootOnly boot;
  boot.on_first_boot = [&] { r.sniffer->unsubscribe(r.handle); };
  r.bus->add_observer(&boot);
  r.send("#5QD\r", kBooted);
  r.bus->advance_to(kBooted + 5000);
  EXPECT_EQ(boot.boots, 2) << "both servos' boots, though the sniffer left during the first";
  EXPECT_EQ(boot.frames, 0) << "frames were not asked for";
  EXPECT_EQ(r.with(R"("event": "boot")").size(), 1u) << "the sniffer heard the boot that ran as it left, then nothing";
  EXPECT_EQ(r.with(R"("dir": "host")").size(), 0u);
  r.bus->remove_observer(&boot);
}
