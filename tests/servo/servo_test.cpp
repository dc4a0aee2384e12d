// Unit tests of the servo firmware state machine, driven with frames from the
// real parser and a kinematic sensor loop, all in virtual time: boot silence,
// RESET, DEFAULT/UPDATE + CONFIRM, RC mode, session vs EEPROM for every config
// row, CID/CB after RESET, every query, positions (multi-turn, origin, gyre, P),
// motion (profile shape, T, replanning, wheel, EM0, H, L, CH/CL), status, safe mode.
#include <gtest/gtest.h>

#include <algorithm>
#include <climits>

#include "emulator/servo/model_table.hpp"
#include "protocol/command.hpp"
#include "servo_rig.hpp"

namespace lss::servo::test {
namespace {

/// Factory max speed of a model, from the data table (never a number buried in a test).
int factory_sd(const char* model = "LSS-ST1") { return model_spec(model).factory[param::kMaxSpeed]; }
std::string qsd(int ddeg_s) { return "*0QSD" + std::to_string(ddeg_s); }
constexpr int kFromTableSd = -1000001;  // ConfigRow.factory: the table's SD (QSD) ...
constexpr int kFromTableSr = -1000002;  // ... or SR (QSR)

// ------------------------------------------------------------------ power

TEST(ServoPower, SilentDuringBootThenAnswers) {
  Rig r;
  r.servo().power_on(0);
  EXPECT_EQ(r.servo().power_state(), PowerState::Booting);
  EXPECT_EQ(r.servo().next_deadline_us(), kBootUs);
  r.run_for(1'200'000);
  EXPECT_TRUE(r.silent("#0Q"));
  r.run_for(60'000);
  EXPECT_EQ(r.servo().power_state(), PowerState::Serial);
  EXPECT_EQ(r.servo().next_deadline_us(), kNever);
  EXPECT_EQ(r.query("#0Q"), "*0Q1");  // limp at rest without a first position
}

TEST(ServoPower, OffIsDeafAndPowerOnRebuildsTheSession) {
  Rig r;
  r.boot();
  r.send("#0SD100");
  EXPECT_EQ(r.query("#0QSD"), "*0QSD100");
  r.servo().power_off(r.now());
  EXPECT_FALSE(r.servo().snapshot().powered);
  EXPECT_TRUE(r.silent("#0QSD"));
  r.boot();
  EXPECT_EQ(r.query("#0QSD"), qsd(factory_sd()));
}

TEST(ServoPower, OffDrawsNothingAndShowsNoLiveReadings) {
  Rig r;
  r.boot();
  r.send("#0D300");
  r.settle();
  const std::int32_t held = r.servo().snapshot().position_ddeg;
  EXPECT_GT(r.servo().snapshot().current_ma, 0);
  r.servo().power_off(r.now());
  r.reading().position_rad += 20.0 * kRadPerDeg;  // turned by hand while off
  r.run_for(10'000);
  const ServoSnapshot s = r.servo().snapshot();
  EXPECT_EQ(s.current_ma, 0);
  EXPECT_EQ(s.voltage_mv, 0);
  EXPECT_EQ(s.velocity_ddeg_s, 0);
  EXPECT_EQ(s.position_ddeg, held) << "the last reading, not a live one";
  EXPECT_EQ(s.status, 0);
  EXPECT_FALSE(r.last_command().bridge_enabled);
}

TEST(ServoPower, ResetIsDeafForTheBootDelayAndRestoresTheSession) {
  Rig r;
  r.boot();
  r.send("#0CSR20");
  r.send("#0SR4");
  EXPECT_EQ(r.query("#0QSR"), "*0QSR4");
  EXPECT_EQ(r.query("#0QSR1"), "*0QSR20");
  r.send("#0RESET");
  EXPECT_EQ(r.servo().power_state(), PowerState::Booting);
  r.run_for(kBootUs - 10'000);
  EXPECT_TRUE(r.silent("#0QSR"));
  r.run_for(20'000);
  EXPECT_EQ(r.query("#0QSR"), "*0QSR20");
  r.send("#0RS");  // the short form
  EXPECT_TRUE(r.silent("#0Q"));
}

TEST(ServoPower, ResetReducesTheVirtualPositionToTheAbsoluteAngle) {
  Rig r;
  r.boot();
  r.send("#0D-4200");
  r.settle();
  EXPECT_EQ(r.query("#0QD"), "*0QD-4200");
  r.send("#0RESET");
  r.run_for(kBootUs + 5000);
  EXPECT_EQ(r.query("#0QD"), "*0QD-600");
  r.send("#0D4800");
  r.settle();
  r.servo().power_off(r.now());
  r.boot();
  EXPECT_EQ(r.query("#0QD"), "*0QD1200");
}

TEST(ServoPower, DefaultWaitsForConfirmAndAnyOtherCommandCancels) {
  Rig r;
  r.boot();
  r.send("#0CO-50");
  r.send("#0DEFAULT");
  r.send("#0LED1");  // cancels
  r.send("#0CONFIRM");
  EXPECT_EQ(r.servo().power_state(), PowerState::Serial);
  EXPECT_EQ(r.query("#0QO1"), "*0QO-50");

  r.send("#0DEFAULT");
  r.send("#0CONFIRM");
  EXPECT_EQ(r.servo().power_state(), PowerState::Booting);  // CONFIRM resets
  r.run_for(kBootUs + 5000);
  EXPECT_EQ(r.query("#0QO1"), "*0QO0");
  EXPECT_EQ(r.query("#0QO"), "*0QO0");
  EXPECT_EQ(r.query("#0QLED"), "*0QLED0");
}

TEST(ServoPower, DefaultRestoresFactoryIdAndBaud) {
  Rig r;
  r.boot();
  r.send("#0CID7");
  r.send("#0CB250000");
  r.send("#0RESET");
  r.run_for(kBootUs + 5000);
  EXPECT_EQ(r.servo().session_id(), 7);
  EXPECT_EQ(r.servo().session_baud(), 250000u);
  r.send("#7DEFAULT");
  r.send("#7CONFIRM");
  r.run_for(kBootUs + 5000);
  EXPECT_EQ(r.servo().session_id(), 0);
  EXPECT_EQ(r.servo().session_baud(), 115200u);
}

TEST(ServoPower, ConfirmWithoutPendingDoesNothing) {
  Rig r;
  r.boot();
  r.send("#0CONFIRM");
  EXPECT_EQ(r.servo().power_state(), PowerState::Serial);
}

TEST(ServoPower, UpdateConfirmIsSilentUntilPowerCycled) {
  Rig r;
  r.boot();
  r.send("#0UPDATE");
  r.send("#0QID");  // any other command cancels
  r.send("#0CONFIRM");
  EXPECT_EQ(r.servo().power_state(), PowerState::Serial);
  r.send("#0UPDATE");
  r.send("#0CONFIRM");
  EXPECT_EQ(r.servo().power_state(), PowerState::FirmwareUpdate);
  r.run_for(5'000'000);
  EXPECT_TRUE(r.silent("#0Q"));
  EXPECT_EQ(r.servo().power_state(), PowerState::FirmwareUpdate);
  r.servo().power_off(r.now());
  r.boot();
  EXPECT_EQ(r.query("#0Q"), "*0Q1");
}

TEST(ServoPower, RcModeAfterResetIsDeafUntilReconfiguredAndPowerCycled) {
  Rig r;
  r.boot();
  r.send("#0CRC1");
  EXPECT_EQ(r.query("#0Q"), "*0Q1");  // takes effect only after RESET
  r.send("#0RESET");
  r.run_for(kBootUs + 5000);
  EXPECT_EQ(r.servo().power_state(), PowerState::Rc);
  EXPECT_EQ(r.servo().snapshot().rc_mode, 1);  // CRC1: RC position
  EXPECT_TRUE(r.silent("#0Q"));
  r.send("#0CRC");  // deaf: cannot change back over serial
  r.servo().power_off(r.now());
  r.boot();
  EXPECT_EQ(r.servo().power_state(), PowerState::Rc);
  r.servo().set_stored_rc_mode(0);  // what the button menu would do
  EXPECT_EQ(r.servo().power_state(), PowerState::Rc);  // until power-cycled
  r.servo().power_off(r.now());
  r.boot();
  EXPECT_EQ(r.servo().power_state(), PowerState::Serial);
  EXPECT_EQ(r.query("#0Q"), "*0Q1");
}

TEST(ServoPower, CrcWithOtherValueStaysSerial) {
  Rig r;
  r.boot();
  r.send("#0CRC2");
  r.send("#0CRC3");
  r.send("#0RESET");
  r.run_for(kBootUs + 5000);
  EXPECT_EQ(r.servo().power_state(), PowerState::Serial);
}

// --------------------------------------------------------------- addressing

TEST(ServoAddressing, OnlyItsIdBroadcastAndAlias) {
  Rig r;
  r.boot();
  EXPECT_TRUE(r.silent("#1QID"));
  EXPECT_TRUE(r.silent("#255QID"));  // no button menu: 255 is never this servo's
  EXPECT_EQ(r.query("#254QID"), "*0QID0");
  r.servo().set_alias_id(9);
  EXPECT_EQ(r.query("#9QID"), "*0QID0");  // duplicate_id fault: answers with its real ID
  r.servo().set_alias_id(std::nullopt);
  EXPECT_TRUE(r.silent("#9QID"));
}

TEST(ServoAddressing, CidTakesEffectAfterReset) {
  Rig r;
  r.boot();
  r.send("#0CID5");
  EXPECT_EQ(r.query("#0QID"), "*0QID0");
  EXPECT_TRUE(r.silent("#5QID"));
  r.send("#0RESET");
  r.run_for(kBootUs + 5000);
  EXPECT_TRUE(r.silent("#0QID"));
  EXPECT_EQ(r.query("#5QID"), "*5QID5");
  EXPECT_EQ(r.query("#254QID"), "*5QID5");
}

TEST(ServoAddressing, CbTakesEffectAfterResetButQbReportsItAtOnce) {
  Rig r;
  r.boot();
  EXPECT_EQ(r.query("#0QB"), "*0QB115200");
  r.send("#0CB9600");
  EXPECT_EQ(r.query("#0QB"), "*0QB9600");
  EXPECT_EQ(r.servo().session_baud(), 115200u);
  r.send("#0CB12345");  // not a supported rate: ignored
  EXPECT_EQ(r.query("#0QB1"), "*0QB9600");
  r.send("#0CB921600");
  r.send("#0RESET");
  r.run_for(kBootUs + 5000);
  EXPECT_EQ(r.servo().session_baud(), 921600u);
}

TEST(ServoAddressing, QidWithNumberIsADelayedReply) {
  Rig r("LSS-ST1", 77, 12);
  r.boot();
  r.replies().clear();
  const TimeUs t = r.now();
  r.send("#254QID150");
  ASSERT_EQ(r.replies().size(), 1u);
  EXPECT_EQ(r.replies()[0].text, "*12QID12");
  EXPECT_EQ(r.replies()[0].ready_us, t + 200 + 12 * 150);
  r.replies().clear();
  r.send("#12QID");
  ASSERT_EQ(r.replies().size(), 1u);
  EXPECT_EQ(r.replies()[0].ready_us, t + ServoTiming{}.reply_latency_us);
}

TEST(ServoAddressing, GroupLineAnswersEachQueryInOrder) {
  Rig r;
  r.boot();
  r.replies().clear();
  r.send("#0QD0QC0");
  ASSERT_EQ(r.replies().size(), 2u);
  EXPECT_EQ(r.replies()[0].text.rfind("*0QD", 0), 0u);
  EXPECT_EQ(r.replies()[1].text.rfind("*0QC", 0), 0u);
}

// ------------------------------------------------------- session vs EEPROM

struct ConfigRow {
  const char* action;   // session command, e.g. "LED"
  const char* config;   // EEPROM command, e.g. "CLED"
  const char* query;    // e.g. "QLED"
  int factory, session_value, stored_value;
};

class ServoConfig : public ::testing::TestWithParam<ConfigRow> {};

TEST_P(ServoConfig, SessionEepromAndReset) {
  ConfigRow c = GetParam();
  if (c.factory == kFromTableSd) c.factory = factory_sd();
  if (c.factory == kFromTableSr) c.factory = static_cast<int>(std::lround(factory_sd() / 60.0));
  Rig r;
  r.boot();
  const std::string q = std::string("#0") + c.query;
  const std::string reply = std::string("*0") + c.query;
  EXPECT_EQ(r.query(q), reply + std::to_string(c.factory));
  EXPECT_EQ(r.query(q + "1"), reply + std::to_string(c.factory));
  // the config row changes the session at once and is stored
  r.send(std::string("#0") + c.config + std::to_string(c.stored_value));
  EXPECT_EQ(r.query(q), reply + std::to_string(c.stored_value));
  EXPECT_EQ(r.query(q + "1"), reply + std::to_string(c.stored_value));
  // the action changes the session only
  if (c.action[0] != '\0') {
    r.send(std::string("#0") + c.action + std::to_string(c.session_value));
    EXPECT_EQ(r.query(q), reply + std::to_string(c.session_value));
    EXPECT_EQ(r.query(q + "0"), reply + std::to_string(c.session_value));
    EXPECT_EQ(r.query(q + "1"), reply + std::to_string(c.stored_value));
  }
  r.send("#0RESET");
  r.run_for(kBootUs + 5000);
  EXPECT_EQ(r.query(q), reply + std::to_string(c.stored_value));
}

INSTANTIATE_TEST_SUITE_P(
    EveryConfigRow, ServoConfig,
    ::testing::Values(ConfigRow{"O", "CO", "QO", 0, 240, -24}, ConfigRow{"AR", "CAR", "QAR", 1800, 2700, 900},
                      ConfigRow{"SD", "CSD", "QSD", kFromTableSd, 1200, 900},
                      ConfigRow{"SR", "CSR", "QSR", kFromTableSr, 45, 20},
                      ConfigRow{"LED", "CLED", "QLED", 0, 3, 5}, ConfigRow{"G", "CG", "QG", 1, -1, -1},
                      ConfigRow{"AS", "CAS", "QAS", 0, -2, 3}, ConfigRow{"AH", "CAH", "QAH", 4, 3, 2},
                      ConfigRow{"AA", "CAA", "QAA", 100, 30, 50}, ConfigRow{"AD", "CAD", "QAD", 100, 8, 15},
                      ConfigRow{"EM", "CEM", "QEM", 1, 0, 0}, ConfigRow{"FPC", "CFPC", "QFPC", 5, 10, 3},
                      ConfigRow{"", "CLB", "QLB", 0, 0, 12}),
    [](const ::testing::TestParamInfo<ConfigRow>& i) { return std::string(i.param.config); });

TEST(ServoConfigMisc, MaxMotorDutyIsASessionValue) {
  Rig r;
  r.boot();
  EXPECT_EQ(r.query("#0QMMD"), "*0QMMD1023");
  r.send("#0MMD600");
  EXPECT_EQ(r.query("#0QMMD"), "*0QMMD600");
  EXPECT_EQ(r.query("#0QMMD1"), "*0QMMD1023");
  r.send("#0RESET");
  r.run_for(kBootUs + 5000);
  EXPECT_EQ(r.query("#0QMMD"), "*0QMMD1023");
}

TEST(ServoConfigMisc, SdAndSrAreOneQuantity) {
  Rig r;
  r.boot();
  r.send("#0SR30");
  EXPECT_EQ(r.query("#0QSD"), "*0QSD1800");
  r.send("#0SD900");
  EXPECT_EQ(r.query("#0QSR"), "*0QSR15");
  r.send("#0CSD1200");
  EXPECT_EQ(r.query("#0QSR1"), "*0QSR20");
}

TEST(ServoConfigMisc, EmTrueWordAndInvalidValuesIgnored) {
  Rig r;
  r.boot();
  r.send("#0EM0");
  r.send("#0EMTrue");
  EXPECT_EQ(r.query("#0QEM"), "*0QEM1");
  r.send("#0G0");
  EXPECT_EQ(r.query("#0QG"), "*0QG1");
  r.send("#0LED9");
  EXPECT_EQ(r.query("#0QLED"), "*0QLED0");
}

TEST(ServoConfigMisc, EepromSurvivesInTheStore) {
  MemoryEepromStore store;
  {
    Servo s(Rig::make_identity("LSS-ST1", 5, 0), ServoTiming{}, store);
    s.power_on(0);
    s.tick(kBootUs);
    protocol::Parser p;
    for (char c : std::string("#0CLED4\r"))
      if (auto f = p.push(static_cast<std::uint8_t>(c))) s.on_frame(*f, kBootUs, [](auto&, auto) {});
  }
  ASSERT_TRUE(store.load(5).has_value());
  EXPECT_EQ(store.load(5)->at("led"), 4);
  Servo again(Rig::make_identity("LSS-ST1", 5, 0), ServoTiming{}, store);
  again.power_on(0);
  again.tick(kBootUs);
  EXPECT_EQ(again.snapshot().led, 4);
  EXPECT_EQ(again.snapshot().eeprom.at("led"), 4);
}

TEST(ServoConfigMisc, DamagedEepromValuesAreCorrected) {
  MemoryEepromStore store;
  store.save(5, EepromImage{{"id", 999}, {"baud", 3}, {"gyre", 0}, {"angular_range_ddeg", 0}, {"future_key", 1}});
  Servo s(Rig::make_identity("LSS-ST1", 5, 2), ServoTiming{}, store);
  s.power_on(0);
  s.tick(kBootUs);
  EXPECT_EQ(s.session_id(), 2);
  EXPECT_EQ(s.session_baud(), 115200u);
  const ServoSnapshot snap = s.snapshot();
  EXPECT_EQ(snap.session.at("gyre"), 1);
  EXPECT_EQ(snap.session.at("angular_range_ddeg"), 1800);
  EXPECT_EQ(snap.eeprom.at("future_key"), 1);  // unknown keys are kept
}

// ----------------------------------------------------------------- queries

TEST(ServoQueries, IdentityAndFirmware) {
  Rig r("LSS-HS1", 424242);
  r.boot();
  EXPECT_EQ(r.query("#0QMS"), "*0QMSLSS-HS1");
  EXPECT_EQ(r.query("#0QN"), "*0QN424242");
  EXPECT_EQ(r.query("#0QF"), "*0QF370");
  EXPECT_EQ(reply_value(r.query("#0QF1"), "*0QF"), 370);
  EXPECT_EQ(reply_value(r.query("#0QF2"), "*0QF"), 0);
  // QF3 is dotted (DESIGN.md "Newer firmware"), from the model table
  EXPECT_EQ(r.query("#0QF3"), "*0QF" + std::string(model_spec("LSS-HS1").firmware_dotted));
  EXPECT_EQ(r.query("#0QSD"), qsd(factory_sd("LSS-HS1")));
}

TEST(ServoQueries, SensorsVoltageTemperatureCurrent) {
  Rig r;
  r.boot();
  r.reading().bus_voltage_v = 11.2;
  r.reading().case_temp_c = 56.4;
  r.reading().supply_current_a = 0.14;
  r.step();
  EXPECT_EQ(r.query("#0QV"), "*0QV11200");
  EXPECT_EQ(r.query("#0QT"), "*0QT564");
  EXPECT_EQ(r.query("#0QC"), "*0QC140");
  const ServoSnapshot s = r.servo().snapshot();
  EXPECT_EQ(s.voltage_mv, 11200);
  EXPECT_EQ(s.temperature_dc, 564);
  EXPECT_EQ(s.current_ma, 140);
  EXPECT_EQ(reply_value(r.query("#0QVT"), "*0QVT"), model_spec("LSS-ST1").protection.voltage_min_mv);
}

TEST(ServoQueries, FirstPosition) {
  Rig r;
  r.boot();
  EXPECT_EQ(r.query("#0QFD"), "*0QFDDIS");
  r.send("#0CFD64");
  EXPECT_EQ(r.query("#0QFD"), "*0QFD64");
  EXPECT_EQ(r.query("#0Q"), "*0Q1");  // stored, not a move now
  r.send("#0RESET");
  r.run_for(kBootUs + 2000);
  EXPECT_EQ(r.query("#0QDT"), "*0QDT64");  // moves there at boot
  r.settle();
  EXPECT_EQ(r.query("#0QD"), "*0QD64");
  EXPECT_EQ(r.query("#0Q"), "*0Q6");
  r.send("#0CFD");
  EXPECT_EQ(r.query("#0QFD"), "*0QFDDIS");
  r.send("#0RESET");
  r.run_for(kBootUs + 2000);
  EXPECT_EQ(r.query("#0QDT"), "*0QDT");
  EXPECT_EQ(r.query("#0Q"), "*0Q1");
}

TEST(ServoQueries, TargetEmptyWithoutTarget) {
  Rig r;
  r.boot();
  EXPECT_EQ(r.query("#0QDT"), "*0QDT");
  EXPECT_EQ(r.query("#0QD3"), "*0QD");
  r.send("#0D6783");
  EXPECT_EQ(r.query("#0QDT"), "*0QDT6783");
  EXPECT_EQ(r.query("#0QD3"), "*0QD6783");
  EXPECT_FALSE(r.servo().snapshot().target_ddeg == std::nullopt);
  r.send("#0WD100");
  EXPECT_EQ(r.query("#0QDT"), "*0QDT");
  r.send("#0D0");
  r.send("#0L");
  EXPECT_EQ(r.query("#0QDT"), "*0QDT");
  EXPECT_EQ(r.servo().snapshot().target_ddeg, std::nullopt);
}

TEST(ServoQueries, LedAndBlink) {
  Rig r;
  r.boot();
  r.send("#0LED3");
  EXPECT_EQ(r.query("#0QLED"), "*0QLED3");
  EXPECT_EQ(r.servo().snapshot().led, 3);
  EXPECT_FALSE(r.servo().snapshot().led_blinking);
  r.send("#0CLB1");  // blink while limp
  EXPECT_EQ(r.query("#0QLB"), "*0QLB1");
  EXPECT_TRUE(r.servo().snapshot().led_blinking);
  r.send("#0H");
  r.step();
  EXPECT_FALSE(r.servo().snapshot().led_blinking);
}

TEST(ServoQueries, IpeKeptAndReported) {
  Rig r;
  r.boot();
  r.send("#0IPE7");
  EXPECT_EQ(r.query("#0QIPE"), "*0QIPE7");
  EXPECT_EQ(r.query("#0QIPE1"), "*0QIPE0");
}

TEST(ServoQueries, EveryQueryRowOfTheTableIsAnswered) {
  Rig r;
  r.boot();
  int rows = 0;
  for (const protocol::CommandSpec& spec : protocol::command_table()) {
    if (spec.kind != protocol::Kind::Query) continue;
    ++rows;
    protocol::Frame f;
    f.id = 0;
    f.spec = &spec;
    std::vector<std::string> got;
    r.servo().on_frame(f, r.now(), [&](const protocol::Reply& rep, TimeUs) { got.emplace_back(rep.view()); });
    ASSERT_EQ(got.size(), 1u) << spec.letters;
    const std::string want = "*0" + std::string(spec.reply.empty() ? spec.letters : spec.reply);
    EXPECT_EQ(got[0].rfind(want, 0), 0u) << got[0];
    EXPECT_EQ(got[0].back(), '\r');
  }
  EXPECT_GT(rows, 30);
}

TEST(ServoQueries, SpeedVariantsDuringAMove) {
  Rig r;
  r.boot();
  r.send("#0H");
  r.send("#0SD600");
  r.send("#0D900");
  r.run_for(500'000);  // cruising at 60 °/s
  EXPECT_EQ(r.query("#0QSD"), "*0QSD600");
  EXPECT_EQ(r.query("#0QSD2"), "*0QSD600");
  EXPECT_EQ(r.query("#0QSD3"), "*0QSD600");
  EXPECT_EQ(r.query("#0QSR2"), "*0QSR10");
  EXPECT_EQ(r.query("#0Q"), "*0Q4");
  r.settle();
  EXPECT_EQ(r.query("#0QSD3"), "*0QSD0");
  EXPECT_EQ(r.query("#0QSD2"), "*0QSD0");
}

TEST(ServoQueries, SnapshotMapsHaveEveryKey) {
  Rig r;
  r.boot();
  const ServoSnapshot s = r.servo().snapshot();
  for (const char* k : {"id", "baud", "origin_ddeg", "angular_range_ddeg", "max_speed_ddeg_s", "led", "gyre",
                        "angular_stiffness", "holding_stiffness", "acceleration", "deceleration",
                        "motion_control", "blink", "filter_position_count", "max_motor_duty", "ipe"}) {
    EXPECT_EQ(s.session.count(k), 1u) << k;
    EXPECT_EQ(s.eeprom.count(k), 1u) << k;
  }
  EXPECT_EQ(s.eeprom.count("first_position_ddeg"), 0u);
  EXPECT_EQ(s.model, "LSS-ST1");
  EXPECT_TRUE(s.powered);
  EXPECT_EQ(s.rc_mode, 0);  // serial
}

// --------------------------------------------------------------- positions

TEST(ServoPositions, VirtualMultiTurnSequenceFromThePage) {
  Rig r;
  r.boot();
  for (int target : {-300, 2100, -4200, 4800, 3300}) {
    r.send("#0D" + std::to_string(target));
    r.settle();
    EXPECT_EQ(r.query("#0QD"), "*0QD" + std::to_string(target));
    EXPECT_NEAR(r.position_deg(), target / 10.0, 1e-6);
  }
}

TEST(ServoPositions, OriginOffsetIsRelativeToFactoryZero) {
  Rig r;
  r.boot();
  r.send("#0O100");
  r.send("#0D0");
  r.settle();
  EXPECT_NEAR(r.position_deg(), 10.0, 1e-6);
  EXPECT_EQ(r.query("#0QD"), "*0QD0");
  r.send("#0O-50");  // not cumulative: relative to factory zero, the servo stays
  r.step();
  EXPECT_EQ(r.query("#0QD"), "*0QD150");
  r.send("#0CO-50");
  r.send("#0D0");
  r.settle();
  EXPECT_NEAR(r.position_deg(), -5.0, 1e-6);
}

TEST(ServoPositions, GyreMirrors) {
  Rig r;
  r.boot();
  r.send("#0G-1");
  r.send("#0D300");
  r.settle();
  EXPECT_NEAR(r.position_deg(), -30.0, 1e-6);
  EXPECT_EQ(r.query("#0QD"), "*0QD300");
  r.send("#0MD100");
  r.settle();
  EXPECT_NEAR(r.position_deg(), -40.0, 1e-6);
  EXPECT_EQ(r.query("#0QD"), "*0QD400");
}

TEST(ServoPositions, RelativeMoveFromThePresentPosition) {
  Rig r;
  r.boot();
  r.send("#0D100");
  r.settle();
  r.send("#0MD123");
  EXPECT_EQ(r.query("#0QDT"), "*0QDT223");
  r.settle();
  r.send("#0MD-500");
  r.settle();
  EXPECT_EQ(r.query("#0QD"), "*0QD-277");
}

TEST(ServoPositions, PulseIsCentredOnTheAngularRange) {
  Rig r;
  r.boot();
  struct { const char* cmd; int qd; } cases[] = {{"#0P1500", 0}, {"#0P2500", 900}, {"#0P1000", -450},
                                                {"#0P3000", 900}, {"#0P100", -900}};
  for (auto c : cases) {
    r.send(c.cmd);
    r.settle();
    EXPECT_EQ(r.query("#0QD"), "*0QD" + std::to_string(c.qd)) << c.cmd;
  }
  r.send("#0P1000");
  r.settle();
  EXPECT_EQ(r.query("#0QP"), "*0QP1000");
  r.send("#0AR900");  // ±45°: P2500 → +45°
  r.send("#0P2500");
  r.settle();
  EXPECT_EQ(r.query("#0QD"), "*0QD450");
  EXPECT_EQ(r.query("#0QP"), "*0QP2500");
  r.send("#0D1000");
  r.settle();
  EXPECT_EQ(r.query("#0QP"), "*0QP-2500");
  EXPECT_EQ(r.query("#0Q"), "*0Q6");  // a D move: holding
  r.send("#0D-1000");
  r.settle();
  EXPECT_EQ(r.query("#0QP"), "*0QP-500");
}

TEST(ServoPositions, OutsideLimitsAfterAPulseMoveWhenPushedOut) {
  Rig r;
  r.boot();
  r.send("#0AR900");
  r.send("#0P2500");
  r.settle();
  EXPECT_EQ(r.query("#0Q"), "*0Q6");
  r.send("#0AR400");  // the range shrinks under the held position
  r.step();
  EXPECT_EQ(r.query("#0Q"), "*0Q7");
}

TEST(ServoPositions, EncoderOffsetFaultShiftsWhatTheFirmwareReads) {
  Rig r;
  r.boot();
  r.send("#0D0");
  r.settle();
  r.servo().set_encoder_offset_ddeg(50);
  r.step();
  EXPECT_EQ(r.query("#0QD"), "*0QD50");
  r.send("#0D200");
  r.settle();
  EXPECT_EQ(r.query("#0QD"), "*0QD200");
  EXPECT_NEAR(r.position_deg(), 15.0, 1e-6);  // the joint really is 5° short
}

// ------------------------------------------------------------------ motion

/// Samples the reference every period over a move: peak speed, peak acceleration, statuses seen.
struct MoveTrace {
  double peak_v_deg_s = 0.0;
  double peak_a_deg_s2 = 0.0;
  TimeUs done_after_us = 0;
  std::vector<int> statuses;  // distinct, in order
};

MoveTrace trace_move(Rig& r, const std::string& cmd, TimeUs max_us = 20'000'000) {
  MoveTrace t;
  const TimeUs start = r.now();
  r.send(cmd);
  double last_v = r.reading().velocity_rad_s / kRadPerDeg;
  while (r.now() - start < max_us) {
    r.step();
    const double v = r.reading().velocity_rad_s / kRadPerDeg;
    t.peak_v_deg_s = std::max(t.peak_v_deg_s, std::fabs(v));
    t.peak_a_deg_s2 = std::max(t.peak_a_deg_s2, std::fabs(v - last_v) / (kPeriodUs * 1e-6));
    last_v = v;
    const int st = static_cast<int>(reply_value(r.query("#0Q"), "*0Q"));
    if (t.statuses.empty() || t.statuses.back() != st) t.statuses.push_back(st);
    if (st == 6) break;
  }
  t.done_after_us = r.now() - start;
  return t;
}

TEST(ServoMotion, DefaultProfileMoves90DegreesWellUnder1200ms) {
  Rig r;
  r.boot();
  r.send("#0D0");
  r.settle();
  const MoveTrace t = trace_move(r, "#0D900");
  EXPECT_LT(t.done_after_us, 1'200'000);
  EXPECT_EQ(r.query("#0QD"), "*0QD900");
}

TEST(ServoMotion, PeakSpeedAndAccelerationMatchSdAndAa) {
  Rig r;
  r.boot();
  r.send("#0H");
  r.send("#0SD1800");
  r.send("#0AA30");  // 300 °/s²
  r.send("#0AD60");  // 600 °/s²
  const MoveTrace t = trace_move(r, "#0D3600");
  EXPECT_NEAR(t.peak_v_deg_s, 180.0, 0.5);
  EXPECT_NEAR(t.peak_a_deg_s2, 600.0, 5.0);
  EXPECT_EQ(t.statuses, (std::vector<int>{3, 4, 5, 6}));
  // duration = D/v + v/(2a) + v/(2d) = 2 + 0.3 + 0.15
  EXPECT_NEAR(t.done_after_us, 2'450'000, 3000);
}

TEST(ServoMotion, SdModifierIsInDegreesPerSecond) {
  Rig r;
  r.boot();
  r.send("#0H");
  const MoveTrace t = trace_move(r, "#0D1800SD90");
  EXPECT_NEAR(t.peak_v_deg_s, 90.0, 0.5);
  EXPECT_EQ(r.query("#0QSD"), qsd(factory_sd()));  // the modifier is for this move only
}

TEST(ServoMotion, SModifierOnPulseIsMicrosecondsPerSecond) {
  Rig r;
  r.boot();
  r.send("#0P1500");
  r.settle();
  const MoveTrace t = trace_move(r, "#0P2500S500");  // 500 µs/s = 45 °/s at AR1800
  EXPECT_NEAR(t.peak_v_deg_s, 45.0, 0.5);
}

TEST(ServoMotion, TimedMoveNeverFinishesEarly) {
  Rig r;
  r.boot();
  r.send("#0H");
  for (int t_ms : {700, 1263, 2500}) {
    r.send("#0D0");
    r.settle();
    const MoveTrace t = trace_move(r, "#0D900T" + std::to_string(t_ms));
    EXPECT_GE(t.done_after_us, t_ms * 1000) << t_ms;
    EXPECT_LE(t.done_after_us, t_ms * 1000 + 2 * kPeriodUs) << t_ms;
  }
}

TEST(ServoMotion, TimedMoveStretchedBySpeedLimit) {
  Rig r;
  r.boot();
  r.send("#0H");
  r.send("#0SD300");  // 30 °/s: 90° takes at least 3 s
  const MoveTrace t = trace_move(r, "#0D900T1000");
  EXPECT_GT(t.done_after_us, 3'000'000);
  EXPECT_NEAR(t.peak_v_deg_s, 30.0, 0.2);
}

TEST(ServoMotion, NewTargetMidMoveReplansSmoothly) {
  Rig r;
  r.boot();
  r.send("#0H");
  r.send("#0SD1800");
  r.send("#0AA20");
  r.send("#0AD20");
  r.send("#0D3600");
  r.run_for(1'500'000);  // cruising at 180 °/s
  const double v_before = r.reading().velocity_rad_s / kRadPerDeg;
  ASSERT_NEAR(v_before, 180.0, 0.5);
  r.send("#0D0");
  double max_jump_deg = 0.0, max_dv = 0.0;
  double p = r.position_deg(), v = v_before;
  for (int i = 0; i < 8000 && r.servo().snapshot().status != 6; ++i) {
    r.step();
    max_jump_deg = std::max(max_jump_deg, std::fabs(r.position_deg() - p));
    const double nv = r.reading().velocity_rad_s / kRadPerDeg;
    max_dv = std::max(max_dv, std::fabs(nv - v));
    p = r.position_deg();
    v = nv;
  }
  EXPECT_LT(max_jump_deg, 180.0 * 1e-3 + 1e-6);  // never faster than the cruise speed
  EXPECT_LE(max_dv, 200.0 * 1e-3 + 1e-6);        // never harder than AD
  EXPECT_EQ(r.query("#0QD"), "*0QD0");
}

TEST(ServoMotion, HaltHoldsWhereItIs) {
  Rig r;
  r.boot();
  r.send("#0H");
  r.send("#0D1800");
  r.run_for(300'000);
  r.send("#0H");
  const double here = r.position_deg();
  r.run_for(500'000);
  EXPECT_NEAR(r.position_deg(), here, 1e-6);
  EXPECT_EQ(r.query("#0Q"), "*0Q6");
  EXPECT_EQ(reply_value(r.query("#0QDT"), "*0QDT"), std::lround(here * 10));
}

TEST(ServoMotion, LimpAndFree) {
  Rig r;
  r.boot();
  r.send("#0D100");
  r.settle();
  r.send("#0L");
  r.step();
  EXPECT_FALSE(r.last_command().bridge_enabled);
  EXPECT_EQ(r.query("#0Q"), "*0Q1");
  r.set_free_velocity_deg_s(30.0);  // someone turns the horn
  r.run_for(2 * kPeriodUs);  // the firmware sees the sensors of the period before
  EXPECT_EQ(r.query("#0Q"), "*0Q2");
  EXPECT_EQ(r.query("#0QWD"), "*0QWD300");
  r.set_free_velocity_deg_s(0.0);
  r.run_for(2 * kPeriodUs);
  EXPECT_EQ(r.query("#0Q"), "*0Q1");
}

TEST(ServoMotion, WheelModesRampAndReport) {
  Rig r;
  r.boot();
  r.send("#0WD900");
  r.step();
  EXPECT_EQ(r.query("#0Q"), "*0Q3");
  r.run_for(500'000);
  EXPECT_EQ(r.query("#0Q"), "*0Q4");
  EXPECT_EQ(r.query("#0QWD"), "*0QWD900");
  EXPECT_EQ(r.query("#0QWR"), "*0QWR15");
  EXPECT_EQ(r.query("#0QSD2"), "*0QSD900");
  EXPECT_EQ(r.query("#0QSD3"), "*0QSD900");
  EXPECT_EQ(r.query("#0QS"), "*0QS1000");  // 90 °/s at AR1800 = 1000 µs/s
  r.send("#0WR-10");
  r.run_for(500'000);
  EXPECT_EQ(r.query("#0QWR"), "*0QWR-10");
  EXPECT_EQ(r.query("#0QWD"), "*0QWD-600");
  r.send("#0G-1");
  EXPECT_EQ(r.query("#0QWD"), "*0QWD600");
  r.send("#0WD0");
  r.run_for(500'000);
  EXPECT_EQ(r.query("#0Q"), "*0Q6");
}

TEST(ServoMotion, MotionControlOffIsFullSpeed) {
  Rig r;
  r.boot();
  r.send("#0EM0");
  r.send("#0D900");
  r.step();
  EXPECT_NEAR(r.position_deg(), 90.0, 1e-6);  // the kinematic plant follows the hold point at once
  r.step();
  EXPECT_EQ(r.query("#0Q"), "*0Q6");
  // T forces the motion controller for that move
  const MoveTrace t = trace_move(r, "#0D0T1000");
  EXPECT_GE(t.done_after_us, 1'000'000);
}

TEST(ServoMotion, CurrentHaltAndHoldModifier) {
  Rig r;
  r.boot();
  r.send("#0H");
  r.send("#0D1800CH400");
  r.run_for(200'000);
  EXPECT_EQ(r.query("#0QDT"), "*0QDT1800");
  r.reading().motor_current_a = 0.45;
  r.step();
  r.reading().motor_current_a = 0.1;
  const double here = r.position_deg();
  r.run_for(200'000);
  EXPECT_NEAR(r.position_deg(), here, 0.5);
  EXPECT_EQ(r.query("#0Q"), "*0Q6");
  EXPECT_NE(r.query("#0QDT"), "*0QDT1800");
}

TEST(ServoMotion, CurrentLimpModifier) {
  Rig r;
  r.boot();
  r.send("#0H");
  r.send("#0WD300CL300");
  r.run_for(200'000);
  r.reading().motor_current_a = -0.35;
  r.run_for(2 * kPeriodUs);
  EXPECT_EQ(r.query("#0Q"), "*0Q1");
  EXPECT_FALSE(r.last_command().bridge_enabled);
}

TEST(ServoMotion, StuckAndBlocked) {
  Rig r;
  r.boot();
  r.send("#0H");
  r.lock(true, 0.97);
  r.send("#0D900");
  r.run_for(600'000);
  EXPECT_EQ(r.query("#0Q"), "*0Q9");  // full duty, not moving
  r.lock(false);
  r.settle();
  EXPECT_EQ(r.query("#0Q"), "*0Q6");
  r.send("#0MMD200");
  r.lock(true, 0.1);  // below the duty cap: stuck, not blocked
  r.send("#0D0");
  r.run_for(600'000);
  EXPECT_EQ(r.query("#0Q"), "*0Q8");
  r.lock(false);
  r.settle();
  r.send("#0MMD1023");
  r.send("#0WD600");
  r.run_for(600'000);
  EXPECT_EQ(r.query("#0Q"), "*0Q4");
  r.lock(true, 0.97);  // a wheel that cannot turn
  r.run_for(400'000);
  EXPECT_EQ(r.query("#0Q"), "*0Q9");
}

TEST(ServoMotion, MovingTooSlowlyForTheProfileIsStuckNotBlocked) {
  Rig r;
  r.boot();
  r.send("#0H");
  r.set_speed_cap_deg_s(100.0);
  r.send("#0SD3600");
  const MoveTrace t = trace_move(r, "#0D18000", 3'000'000);
  EXPECT_NE(std::find(t.statuses.begin(), t.statuses.end(), 8), t.statuses.end());
  EXPECT_EQ(std::find(t.statuses.begin(), t.statuses.end(), 9), t.statuses.end());
}

TEST(ServoMotion, BootWithUnreadableSensorsStaysFinite) {
  Rig r;
  r.reading().position_rad = NAN;
  r.boot();
  r.reading().position_rad = 0.5;
  r.run_for(2000);
  EXPECT_EQ(r.query("#0QD"), "*0QD286");  // 0.5 rad = 28.6°
  r.send("#0D0");
  r.settle();
  EXPECT_EQ(r.query("#0QD"), "*0QD0");
}

TEST(ServoMotion, ExtremeValuesNeverCrash) {
  Rig r;
  r.boot();
  r.send("#0D2147483647");
  r.run_for(10'000);
  r.send("#0D-2147483648T2147483647");
  r.run_for(10'000);
  r.send("#0MD2147483647SD2147483647");
  r.run_for(10'000);
  r.send("#0WD-2147483648");
  r.run_for(10'000);
  r.send("#0QID2147483647");
  r.reading().position_rad = NAN;
  r.run_for(2000);
  r.reading().position_rad = 0;
  r.send("#0H");
  r.run_for(2000);
  EXPECT_FALSE(r.query("#0QD").empty());
}

// -------------------------------------------------------------- safe mode

TEST(ServoSafeMode, OverTemperatureLatchesUntilResetAndReentersIfStillHot) {
  Rig r;
  r.boot();
  r.send("#0D300");
  r.settle();
  r.reading().case_temp_c = 86.0;
  r.step();
  EXPECT_EQ(r.query("#0Q"), "*0Q10");
  EXPECT_EQ(r.query("#0Q1"), "*0Q3");
  EXPECT_FALSE(r.last_command().bridge_enabled);  // limp
  EXPECT_TRUE(r.servo().snapshot().led_blinking);
  r.send("#0D0");  // no motion in safe mode
  r.step();
  EXPECT_FALSE(r.last_command().bridge_enabled);
  r.reading().case_temp_c = 40.0;
  r.run_for(100'000);
  EXPECT_EQ(r.query("#0Q"), "*0Q10");  // latched
  r.reading().case_temp_c = 90.0;
  r.send("#0RESET");
  r.run_for(kBootUs + 5000);
  EXPECT_EQ(r.query("#0Q"), "*0Q10");  // still hot: at once again
  r.reading().case_temp_c = 40.0;
  r.send("#0RESET");
  r.run_for(kBootUs + 5000);
  EXPECT_EQ(r.query("#0Q"), "*0Q1");
  EXPECT_EQ(r.query("#0Q1"), "*0Q0");
}

TEST(ServoSafeMode, VoltageOutOfRange) {
  Rig r;
  r.boot();
  r.reading().bus_voltage_v = 15.0;
  r.run_for(5000);
  EXPECT_EQ(r.query("#0Q"), "*0Q1");  // debounced
  r.run_for(30'000);
  EXPECT_EQ(r.query("#0Q1"), "*0Q2");
  EXPECT_EQ(r.servo().snapshot().safe_mode_reason, 2);
  EXPECT_EQ(r.servo().snapshot().status, 10);
}

TEST(ServoSafeMode, PeakCurrentTooLong) {
  Rig r;
  r.boot();
  r.send("#0H");
  const ProtectionLimits& lim = model_spec("LSS-ST1").protection;
  r.reading().motor_current_a = lim.peak_current_a + 0.1;
  r.run_for(lim.peak_current_time_us - 50'000);
  EXPECT_EQ(r.query("#0Q1"), "*0Q0");
  r.run_for(100'000);
  EXPECT_EQ(r.query("#0Q1"), "*0Q1");
}

}  // namespace
}  // namespace lss::servo::test
