// Unit tests of the daemon's options: ID lists, addresses, the TOML loader, the
// command line and its precedence over the file, and the one-line errors.
#include "emulator/setup/options.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace lss::daemon {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

Options from_toml(std::string_view text) {
  Options o;
  load_config_text(text, "test.toml", o);
  finalize(o);
  return o;
}

// Runs parse_command_line on a vector of arguments (argv[0] added).
CommandLine cli(std::vector<std::string> args) {
  std::vector<const char*> argv{"lss-emu"};
  for (const auto& a : args) argv.push_back(a.c_str());
  return parse_command_line(static_cast<int>(argv.size()), argv.data());
}

TEST(IdList, RangesAndSingles) {
  EXPECT_EQ(parse_id_list("0-5,10", "k"), (std::vector<std::uint8_t>{0, 1, 2, 3, 4, 5, 10}));
  EXPECT_EQ(parse_id_list(" 7 ", "k"), (std::vector<std::uint8_t>{7}));
  EXPECT_EQ(parse_id_list("10,2", "k"), (std::vector<std::uint8_t>{2, 10}));
  EXPECT_EQ(parse_id_list("0-250", "k").size(), 251u);
}

struct BadIdCase {
  const char* text;
  const char* fragment;
};
class BadIdList : public ::testing::TestWithParam<BadIdCase> {};
TEST_P(BadIdList, NamesKeyAndValue) {
  std::string e = error_of([] { parse_id_list(GetParam().text, "--servos"); });
  EXPECT_NE(e.find("--servos"), std::string::npos) << e;
  EXPECT_NE(e.find(GetParam().text), std::string::npos) << e;
  EXPECT_NE(e.find(GetParam().fragment), std::string::npos) << e;
}
INSTANTIATE_TEST_SUITE_P(Cases, BadIdList,
                         ::testing::Values(BadIdCase{"", "expected IDs"}, BadIdCase{"5-2", "bad range"},
                                           BadIdCase{"0-254", "bad range"}, BadIdCase{"a", "bad part"},
                                           BadIdCase{"1,,2", "bad part"}, BadIdCase{"1,1", "listed twice"},
                                           BadIdCase{"-3", "bad part"}, BadIdCase{"300", "bad range"}));

TEST(ListenAddress, LoopbackAndRemote) {
  auto a = parse_listen_address("127.0.0.1:0", "--tcp", false);
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, 0);
  EXPECT_TRUE(a.loopback);
  EXPECT_EQ(parse_listen_address("localhost:8080", "--tcp", false).port, 8080);
  EXPECT_EQ(parse_listen_address("[::1]:9", "--tcp", false).host, "::1");
  EXPECT_NE(error_of([] { parse_listen_address("0.0.0.0:1", "--tcp", false); }).find("--allow-remote"),
            std::string::npos);
  EXPECT_FALSE(parse_listen_address("0.0.0.0:1", "--tcp", true).loopback);
  EXPECT_NE(error_of([] { parse_listen_address("127.0.0.1", "--tcp", false); }).find("HOST:PORT"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_listen_address("127.0.0.1:70000", "--tcp", false); }).find("port"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_listen_address("example.org:1", "--tcp", true); }).find("IP address"),
            std::string::npos);
}

TEST(Defaults, EmbeddedBus) {
  Options o;
  finalize(o);
  ASSERT_EQ(o.buses.size(), 1u);
  const auto& b = o.buses[0];
  EXPECT_EQ(b.pty, "/tmp/ttyLSS0");
  EXPECT_EQ(b.baud, 115200u);
  ASSERT_EQ(b.servos.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(b.servos[i].id, i);
    EXPECT_EQ(b.servos[i].model, "LSS-ST1");
    EXPECT_FALSE(b.servos[i].serial.has_value());  // the bus derives it
  }
  EXPECT_EQ(o.seed, bus::kDefaultSeed);
  EXPECT_FALSE(o.state_dir.empty());
  EXPECT_DOUBLE_EQ(o.boot_delay_s, 1.25);
}

TEST(Baud, SupportedList) {
  for (std::uint32_t b : {9600u, 19200u, 38400u, 57600u, 115200u, 230400u, 250000u, 460800u, 500000u, 750000u,
                          921600u})
    EXPECT_EQ(cli({"--baud", std::to_string(b)}).options.buses[0].baud, b) << b;
  for (std::uint32_t b : {0u, 1200u, 100000u, 1000000u}) EXPECT_EQ(cli({"--baud", std::to_string(b)}).exit_code, 2) << b;
}

TEST(Toml, SingleBusAtTopLevel) {
  auto o = from_toml(R"(
log_level = "debug"
timing = "fast"
boot_delay = 0
seed = 7
pty = "/tmp/x/ttyA"
tcp = "127.0.0.1:0"
baud = 500000
model = "LSS-HT1"
servos = "1-3"
supply_mv = 11100
[[servo]]
id = 2
model = "LSS-HS1"
eeprom = { origin_ddeg = 100 }
load = { inertia_kg_m2 = 0.001, mass_kg = 0.05, arm_m = 0.1, gravity = false }
joint = "elbow"
)");
  EXPECT_EQ(o.log_level, "debug");
  EXPECT_EQ(o.timing, bus::Timing::Fast);
  EXPECT_EQ(o.boot_delay_s, 0.0);
  EXPECT_EQ(o.seed, 7u);
  ASSERT_EQ(o.buses.size(), 1u);
  const auto& b = o.buses[0];
  EXPECT_EQ(b.pty, "/tmp/x/ttyA");
  EXPECT_EQ(b.baud, 500000u);
  EXPECT_EQ(b.supply_mv, 11100);
  ASSERT_EQ(b.servos.size(), 3u);
  EXPECT_EQ(b.servos[0].model, "LSS-HT1");
  EXPECT_EQ(b.servos[1].model, "LSS-HS1");
  EXPECT_EQ(b.servos[1].eeprom.at("origin_ddeg"), 100);
  EXPECT_DOUBLE_EQ(b.servos[1].load->inertia_kg_m2, 0.001);
  EXPECT_DOUBLE_EQ(b.servos[1].load->mass_kg, 0.05);
  EXPECT_FALSE(b.servos[1].load->gravity);
  EXPECT_DOUBLE_EQ(b.servos[0].load->mass_kg, 0.0);
  EXPECT_TRUE(b.servos[0].load->gravity);
  EXPECT_EQ(b.servos[1].joint, "elbow");
  EXPECT_EQ(b.servos[0].joint, "");  // lss_<id>
}

TEST(Toml, SeveralBusesInheritTopLevel) {
  auto o = from_toml(R"(
baud = 230400
[[bus]]
name = "arm"
servos = [0, 1]
[[bus]]
tcp = "127.0.0.1:0"
pty = ""
[[bus.servo]]
id = 9
)");
  ASSERT_EQ(o.buses.size(), 2u);
  EXPECT_EQ(o.buses[0].name, "arm");
  EXPECT_EQ(o.buses[0].pty, "/tmp/ttyLSS0");
  EXPECT_EQ(o.buses[0].baud, 230400u);
  EXPECT_EQ(o.buses[0].servos.size(), 2u);
  EXPECT_EQ(o.buses[1].name, "bus1");
  EXPECT_EQ(o.buses[1].pty, "");
  ASSERT_EQ(o.buses[1].servos.size(), 1u);  // servo entries alone define the IDs
  EXPECT_EQ(o.buses[1].servos[0].id, 9);
  EXPECT_EQ(o.buses[1].baud, 230400u);
}

struct BadTomlCase {
  const char* text;
  const char* key;
  const char* fragment;
};
class BadToml : public ::testing::TestWithParam<BadTomlCase> {};
TEST_P(BadToml, OneLineNamingKey) {
  std::string e = error_of([] { from_toml(GetParam().text); });
  EXPECT_NE(e.find("test.toml"), std::string::npos) << e;
  EXPECT_NE(e.find(GetParam().key), std::string::npos) << e;
  EXPECT_NE(e.find(GetParam().fragment), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}
INSTANTIATE_TEST_SUITE_P(
    Cases, BadToml,
    ::testing::Values(BadTomlCase{"colour = 1", "colour", "unknown key"},
                      BadTomlCase{"baud = 1234", "baud = 1234", "unsupported baud"},
                      BadTomlCase{"baud = \"fast\"", "baud", "expected an integer"},
                      BadTomlCase{"servos = \"0-300\"", "servos", "bad range"},
                      BadTomlCase{"model = \"LSS-XX\"", "model", "unknown model"},
                      BadTomlCase{"timing = \"slow\"", "timing", "real or fast"},
                      BadTomlCase{"boot_delay = -1", "boot_delay", "seconds"},
                      BadTomlCase{"[[bus]]\nspeed = 3", "bus[0].speed", "unknown key"},
                      BadTomlCase{"[[servo]]\nmodel = \"LSS-ST1\"", "servo[0].id", "needs an id"},
                      BadTomlCase{"servos = \"1-2\"\n[[servo]]\nid = 5", "servo.id = 5", "not in"},
                      BadTomlCase{"[[servo]]\nid = 1\ncolour = 2", "servo[0].colour", "unknown key"},
                      BadTomlCase{"[[servo]]\nid = 1\njoint = \"\"", "servo[0].joint", "a joint name"},
                      BadTomlCase{"[[servo]]\nid = 1\njoint = 3", "servo[0].joint", "expected a string"},
                      BadTomlCase{"load = { mass = 1 }", "load.mass", "unknown key"},
                      BadTomlCase{"load = { mass_kg = -1 }", "load.mass_kg", "expected 0 to"},
                      BadTomlCase{"[[servo]]\nid = 1\neeprom = { colour = 3 }", "servo[0].eeprom.colour", "unknown EEPROM key"},
                      BadTomlCase{"[[servo]]\nid = 1\neeprom = { led = \"red\" }", "servo[0].eeprom.led", "expected an integer"},
                      BadTomlCase{"this is not toml", "test.toml:1", "invalid TOML"},
                      // Found by fuzz_front_ends: toml++ 3.3.0 meets undefined behaviour here (emulator/toml_text.hpp).
                      BadTomlCase{"ambient_dc = 250 \xC2\xB0" "C", "test.toml:1:18: invalid TOML", "non-ASCII character"},
                      BadTomlCase{"log_level = \"loud\"", "log_level", "expected one of"},
                      // Found by fuzz_front_ends: a quoted key or a string value may hold a line break.
                      BadTomlCase{"\"col\\nour\" = 1", "col\\nour", "unknown key"},
                      BadTomlCase{"model = \"LSS\\nXX\"", "LSS\\nXX", "unknown model"}));

TEST(Finalize, Conflicts) {
  EXPECT_NE(error_of([] { from_toml("[[bus]]\nname=\"a\"\n[[bus]]\nname=\"a\"\n"); }).find("two buses"),
            std::string::npos);
  EXPECT_NE(error_of([] { from_toml("pty = \"/tmp/same\"\n[[bus]]\n[[bus]]\n"); }).find("two buses use this pty"),
            std::string::npos);
  EXPECT_NE(error_of([] { from_toml("pty = \"\"\n"); }).find("no endpoint"), std::string::npos);
  EXPECT_NE(error_of([] { from_toml("tcp = \"10.1.2.3:5\"\n"); }).find("--allow-remote"), std::string::npos);
  EXPECT_NE(error_of([] { from_toml("name = \"a/b\"\n"); }).find("name"), std::string::npos);
}

class TempFile {
 public:
  explicit TempFile(const std::string& text) {
    static int n = 0;
    path_ = std::filesystem::temp_directory_path() /
            ("lss-options-test-" + std::to_string(::getpid()) + "-" + std::to_string(n++) + ".toml");
    std::ofstream(path_) << text;
  }
  ~TempFile() { std::filesystem::remove(path_); }
  std::string path() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

TEST(CommandLine, CliWinsOverFile) {
  TempFile f("baud = 230400\nservos = \"0-9\"\ntiming = \"fast\"\n[[servo]]\nid = 8\nmodel = \"LSS-HS1\"\n");
  auto r = cli({"--config", f.path(), "--baud", "9600", "--servos", "1,8", "--pty", "/tmp/p", "--timing", "real",
                "--state-dir", "/tmp/s"});
  ASSERT_FALSE(r.exit_code.has_value());
  const auto& b = r.options.buses[0];
  EXPECT_EQ(b.baud, 9600u);
  ASSERT_EQ(b.servos.size(), 2u);
  EXPECT_EQ(b.servos[1].id, 8);
  EXPECT_EQ(b.servos[1].model, "LSS-HS1");
  EXPECT_EQ(b.pty, "/tmp/p");
  EXPECT_EQ(r.options.timing, bus::Timing::Real);
  EXPECT_EQ(r.options.state_dir, "/tmp/s");
}

TEST(CommandLine, FileValuesKeptWhenCliSilent) {
  TempFile f("baud = 230400\n");
  auto r = cli({"--config", f.path()});
  ASSERT_FALSE(r.exit_code.has_value());
  EXPECT_EQ(r.options.buses[0].baud, 230400u);
}

TEST(CommandLine, ErrorsExitTwo) {
  for (const auto& args : std::vector<std::vector<std::string>>{{"--baud", "1234"},
                                                                {"--baud", "fast"},
                                                                {"--servos", "1-"},
                                                                {"--config", "/nonexistent/x.toml"},
                                                                {"--tcp", "0.0.0.0:0"},
                                                                {"--tcp", "nohost"},
                                                                {"--control", "1.2.3.4:80"},
                                                                {"--timing", "slow"},
                                                                {"--log-level", "loud"},
                                                                {"--boot-delay", "x"},
                                                                {"--seed", "-1"},
                                                                {"--no-such-option"},
                                                                {"--physics", "rigid"}}) {
    auto r = cli(args);
    ASSERT_TRUE(r.exit_code.has_value()) << args[0];
    EXPECT_EQ(*r.exit_code, 2) << args[0];
  }
}

// The one error line of a command line that fails (stderr), and its exit status.
std::pair<int, std::string> cli_error(std::vector<std::string> args) {
  ::testing::internal::CaptureStderr();
  auto r = cli(std::move(args));
  std::string err = ::testing::internal::GetCapturedStderr();
  return {r.exit_code.value_or(-1), err};
}

TEST(CommandLine, ErrorsNameTheOptionTyped) {
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> fragments;
  };
  for (const auto& c : std::vector<Case>{
           {{"--pty", "none"}, {"--pty = none", "no endpoint"}},
           {{"--tcp", "0.0.0.0:0"}, {"--tcp = \"0.0.0.0:0\"", "--allow-remote"}},
           {{"--control", "1.2.3.4:80"}, {"--control = \"1.2.3.4:80\"", "--allow-remote"}},
           {{"--tcp", "127.0.0.1"}, {"--tcp", "HOST:PORT"}},
           {{"--servos", "251"}, {"--servos = \"251\"", "0-250"}},
           {{"--servos", "0-253"}, {"--servos = \"0-253\"", "bad range"}},
           {{"--seed", "-1"}, {"--seed = -1", "non-negative"}},
       }) {
    auto [status, err] = cli_error(c.args);
    EXPECT_EQ(status, 2) << c.args[0];
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    for (const auto& f : c.fragments) EXPECT_NE(err.find(f), std::string::npos) << err;
  }
}

TEST(CommandLine, FileErrorsNameTheFileAndKey) {
  TempFile f("tcp = \"10.0.0.1:5\"\n");
  auto [status, err] = cli_error({"--config", f.path()});
  EXPECT_EQ(status, 2);
  EXPECT_NE(err.find(f.path() + ": tcp = \"10.0.0.1:5\""), std::string::npos) << err;
  // The command line's --allow-remote covers the file's address.
  EXPECT_FALSE(cli({"--config", f.path(), "--allow-remote"}).exit_code.has_value());
  TempFile g("pty = \"none\"\n");
  std::tie(status, err) = cli_error({"--config", g.path()});
  EXPECT_NE(err.find(g.path() + ": pty = \"none\""), std::string::npos) << err;
  // The command line fixes what the file lacks.
  EXPECT_FALSE(cli({"--config", g.path(), "--tcp", "127.0.0.1:0"}).exit_code.has_value());
}

TEST(Toml, IdsAreBusIds) {
  EXPECT_EQ(from_toml("servos = \"250\"").buses[0].ids, (std::vector<std::uint8_t>{250}));
  EXPECT_NE(error_of([] { from_toml("[[servo]]\nid = 251"); }).find("test.toml: servo[0].id = 251: expected 0 to 250"),
            std::string::npos);
  EXPECT_NE(error_of([] { from_toml("servos = [1, 251]"); }).find("bad range"), std::string::npos);
}

TEST(Toml, CommandLineOnlyKeys) {
  EXPECT_NE(error_of([] { from_toml("config = \"x.toml\""); }).find("only on the command line (--config)"),
            std::string::npos);
  EXPECT_NE(error_of([] { from_toml("[[bus]]\nseed = 3"); }).find("bus[0].seed = 3: unknown key"),
            std::string::npos);
}

TEST(CommandLine, AllowRemoteAcceptsAnyAddress) {
  auto r = cli({"--tcp", "0.0.0.0:0", "--allow-remote"});
  EXPECT_FALSE(r.exit_code.has_value());
}

TEST(CommandLine, HelpExitsZero) {
  auto r = cli({"--help"});
  ASSERT_TRUE(r.exit_code.has_value());
  EXPECT_EQ(*r.exit_code, 0);
}

TEST(CommandLine, ListCommandsSkipsValidation) {
  auto r = cli({"--list-commands", "--pty", ""});
  EXPECT_FALSE(r.exit_code.has_value());
  EXPECT_TRUE(r.options.list_commands);
}

// --- paths in a config file: relative to the file's directory -----------------------------------

TEST(ConfigPaths, RelativePathsInAFileAreRelativeToItsDirectory) {
  Options o;
  load_config_text("mjcf = \"robot.xml\"\nscenario = \"../s/fall.toml\"\ncontrol_token_file = \"token\"\n"
                   "state_dir = \"state\"\nrecord = \"runs/r.rec\"\nsniff = \"s.jsonl\"\ntrace = \"t.csv\"\n"
                   "pty = \"ttyA\"\n[[bus]]\n[[bus]]\nname = \"b\"\nmjcf = \"/abs/arm.xml\"\nsniff = \"-\"\n"
                   "pty = \"none\"\ntcp = \"127.0.0.1:0\"\n",
                   "cfg/robots/c.toml", o);
  EXPECT_EQ(o.scenario, "cfg/s/fall.toml");
  EXPECT_EQ(o.control_token_file, "cfg/robots/token");
  EXPECT_EQ(o.state_dir, "cfg/robots/state");
  EXPECT_EQ(o.record, "cfg/robots/runs/r.rec");
  ASSERT_EQ(o.buses.size(), 2u);
  EXPECT_EQ(o.buses[0].mjcf, "cfg/robots/robot.xml");  // the top level's bus keys are every bus's defaults
  EXPECT_EQ(o.buses[0].sniff, "cfg/robots/s.jsonl");
  EXPECT_EQ(o.buses[0].trace, "cfg/robots/t.csv");
  EXPECT_EQ(o.buses[0].pty, "cfg/robots/ttyA");
  EXPECT_EQ(o.buses[1].mjcf, "/abs/arm.xml") << "an absolute path stays";
  EXPECT_EQ(o.buses[1].sniff, "-") << "stderr stays";
  EXPECT_EQ(o.buses[1].pty, "") << "none: no pty";
  // A file in the working directory: the paths as written.
  Options here;
  load_config_text("mjcf = \"robot.xml\"\n", "c.toml", here);
  EXPECT_EQ(here.buses[0].mjcf, "robot.xml");
}

TEST(ConfigPaths, ATildeInAFileIsTheHomeDirectory) {
  const char* old = std::getenv("HOME");
  const std::string saved = old ? old : "";
  ::setenv("HOME", "/home/ada", 1);
  Options o;
  load_config_text("state_dir = \"~/lss/state\"\ntrace = \"~\"\nrecord = \"~ada/r.rec\"\nsniff = \"a~/s.jsonl\"\n",
                   "cfg/c.toml", o);
  EXPECT_EQ(o.state_dir, "/home/ada/lss/state") << "~/ is $HOME/, as a shell would expand it";
  EXPECT_EQ(o.buses[0].trace, "/home/ada");
  EXPECT_EQ(o.record, "cfg/~ada/r.rec") << "only ~ and ~/ are expanded";
  EXPECT_EQ(o.buses[0].sniff, "cfg/a~/s.jsonl");
  ::unsetenv("HOME");
  EXPECT_EQ(error_of([] {
              Options none;
              load_config_text("state_dir = \"~/lss\"\n", "c.toml", none);
            }),
            "c.toml: state_dir = \"~/lss\": ~ is the home directory, but HOME is not set");
  if (old) ::setenv("HOME", saved.c_str(), 1);
}

TEST(ConfigPaths, TheCommandLinesPathsStayRelativeToTheWorkingDirectory) {
  const auto dir = std::filesystem::temp_directory_path() / ("lss-options-paths-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "models");
  std::ofstream(dir / "models" / "robot.xml") << "<mujoco/>";
  std::ofstream(dir / "models" / "c.toml") << "mjcf = \"robot.xml\"\nstate_dir = \"st\"\n";
  auto r = cli({"--config", (dir / "models" / "c.toml").string(), "--pty", "none", "--tcp", "127.0.0.1:0"});
  ASSERT_FALSE(r.exit_code.has_value());
  EXPECT_EQ(r.options.buses[0].mjcf, (dir / "models" / "robot.xml").string()) << "found beside the file";
  EXPECT_EQ(r.options.state_dir, (dir / "models" / "st").string());
  auto c = cli({"--config", (dir / "models" / "c.toml").string(), "--mjcf", "other.xml", "--state-dir", "st2",
                "--pty", "none", "--tcp", "127.0.0.1:0", "--write-mjcf", "out.xml"});
  ASSERT_FALSE(c.exit_code.has_value());
  EXPECT_EQ(c.options.buses[0].mjcf, "other.xml") << "the command line's path as typed";
  EXPECT_EQ(c.options.state_dir, "st2");
  std::filesystem::remove_all(dir);
}

TEST(ConfigPaths, AMissingFileIsNamedAsTypedWithThePathLookedAt) {
  const auto dir = std::filesystem::temp_directory_path() / ("lss-options-missing-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string cfg = (dir / "c.toml").string();
  std::ofstream(cfg) << "mjcf = \"models/robot.xml\"\n";
  testing::internal::CaptureStderr();
  auto r = cli({"--config", cfg, "--pty", "none", "--tcp", "127.0.0.1:0"});
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(err.find(cfg + ": mjcf = \"models/robot.xml\": no such file (looked at " +
                     (dir / "models" / "robot.xml").string() +
                     ": a relative path in a config file is relative to the file's directory)"),
            std::string::npos)
      << err;
  // Typed on the command line: named as typed, nothing looked up elsewhere.
  EXPECT_EQ(error_of([] {
              Options o;
              o.buses[0].mjcf = "nowhere.xml";
              o.origin.clear();
              o.buses[0].origin["mjcf"] = {"--mjcf", "nowhere.xml"};
              finalize(o);
            }),
            "--mjcf = nowhere.xml: no such file");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace lss::daemon
