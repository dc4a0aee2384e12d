// FileEepromStore: round trip, corrupt files refused or set aside, and a write
// "killed" at every file system step leaves the old or the new content.
#include "emulator/servo/eeprom_store.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <random>
#include <sstream>

namespace fs = std::filesystem;
using lss::servo::EepromImage;
using lss::servo::EepromStoreError;
using lss::servo::FileEepromStore;
using lss::servo::FileOps;

namespace {

/// A fresh temporary directory, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = fs::temp_directory_path() /
            ("lss-eeprom-test-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

/// The process "dies" at this point: nothing after it runs.
struct Killed {};

/// Real POSIX operations, but the n-th step (0-based) kills the process. A
/// killed write leaves half of its bytes on disk, as a crash mid-write would.
class KillingOps final : public FileOps {
 public:
  KillingOps(int kill_at) : real_(lss::servo::posix_file_ops()), kill_at_(kill_at) {}
  int open_for_write(const fs::path& p) override {
    step();
    return real_->open_for_write(p);
  }
  void write_all(int fd, std::string_view data) override {
    if (dead_ || steps_ == kill_at_) {
      if (!dead_) real_->write_all(fd, data.substr(0, data.size() / 2));
      dead_ = true;
      throw Killed{};
    }
    ++steps_;
    real_->write_all(fd, data);
  }
  void fsync(int fd) override {
    step();
    real_->fsync(fd);
  }
  void close(int fd) override {
    if (dead_ || steps_ == kill_at_) {
      real_->close(fd);  // the kernel closes a dead process's descriptors
      dead_ = true;
      throw Killed{};
    }
    ++steps_;
    real_->close(fd);
  }
  void rename(const fs::path& a, const fs::path& b) override {
    step();
    real_->rename(a, b);
  }
  void fsync_dir(const fs::path& d) override {
    step();
    real_->fsync_dir(d);
  }
  int steps() const { return steps_; }
  bool dead() const { return dead_; }

 private:
  void step() {
    if (dead_ || steps_ == kill_at_) {
      dead_ = true;
      throw Killed{};
    }
    ++steps_;
  }
  std::shared_ptr<FileOps> real_;
  int kill_at_;
  int steps_ = 0;
  bool dead_ = false;
};

/// Operations that fail like a full disk at write time.
class FullDiskOps final : public FileOps {
 public:
  FullDiskOps() : real_(lss::servo::posix_file_ops()) {}
  int open_for_write(const fs::path& p) override { return real_->open_for_write(p); }
  void write_all(int, std::string_view) override {
    throw std::system_error(ENOSPC, std::generic_category(), "write");
  }
  void fsync(int fd) override { real_->fsync(fd); }
  void close(int fd) override { real_->close(fd); }
  void rename(const fs::path& a, const fs::path& b) override { real_->rename(a, b); }
  void fsync_dir(const fs::path& d) override { real_->fsync_dir(d); }

 private:
  std::shared_ptr<FileOps> real_;
};

}  // namespace

TEST(FileEepromStore, FreshServoHasNoImage) {
  TempDir dir;
  FileEepromStore store(dir.path());
  EXPECT_FALSE(store.load(12345678).has_value());
}

TEST(FileEepromStore, RoundTripSurvivesANewStore) {
  TempDir dir;
  EepromImage image{{"id", 5}, {"baud", 115200}, {"origin_ddeg", -24}};
  {
    FileEepromStore store(dir.path());
    store.save(12345678, image);
  }
  FileEepromStore again(dir.path());
  auto loaded = again.load(12345678);
  ASSERT_TRUE(loaded.has_value());
  EXPECT_EQ(*loaded, image);
  EXPECT_FALSE(again.load(12345679).has_value());
  EXPECT_FALSE(fs::exists(dir.path() / "servo-12345678.json.tmp"));
}

TEST(FileEepromStore, CreatesTheStateDirectory) {
  TempDir dir;
  fs::path nested = dir.path() / "a" / "b";
  FileEepromStore store(nested);
  store.save(1, {{"id", 1}});
  EXPECT_TRUE(fs::exists(nested / "servo-1.json"));
}

TEST(FileEepromStore, CorruptFileIsRefusedNamingIt) {
  TempDir dir;
  fs::path file = dir.path() / "servo-42.json";
  write_text(file, "{\"format\": \"lss-emu-eeprom\", \"version\": 1, \"ser");
  try {
    FileEepromStore store(dir.path());
    FAIL() << "a corrupt file was accepted";
  } catch (const EepromStoreError& e) {
    EXPECT_EQ(e.file(), file);
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::exists(file)) << "the corrupt file must be left in place";
}

TEST(FileEepromStore, WrongShapesAreRefused) {
  const std::vector<std::string> bad = {
      "",
      "[]",
      "{\"format\": \"other\", \"version\": 1, \"serial\": 7, \"values\": {}}",
      "{\"format\": \"lss-emu-eeprom\", \"version\": 2, \"serial\": 7, \"values\": {}}",
      "{\"format\": \"lss-emu-eeprom\", \"version\": 1, \"serial\": 8, \"values\": {}}",
      "{\"format\": \"lss-emu-eeprom\", \"version\": 1, \"serial\": 7}",
      "{\"format\": \"lss-emu-eeprom\", \"version\": 1, \"serial\": 7, \"values\": {\"id\": \"5\"}}",
      "{\"format\": \"lss-emu-eeprom\", \"version\": 1, \"serial\": 7, \"values\": {\"id\": 1.5}}",
      "{\"format\": \"lss-emu-eeprom\", \"version\": 1, \"serial\": 7, \"values\": {\"id\": 99999999999}}",
  };
  for (const auto& text : bad) {
    EXPECT_THROW(FileEepromStore::decode("servo-7.json", text, 7), EepromStoreError) << text;
  }
  EXPECT_NO_THROW(FileEepromStore::decode(
      "servo-7.json", "{\"format\": \"lss-emu-eeprom\", \"version\": 1, \"serial\": 7, \"values\": {\"id\": -3}}", 7));
}

TEST(FileEepromStore, ResetCorruptSetsTheFileAside) {
  TempDir dir;
  fs::path file = dir.path() / "servo-42.json";
  write_text(file, "garbage");
  fs::path first_aside = dir.path() / "servo-42.json.corrupt-1";
  write_text(first_aside, "an older casualty");
  FileEepromStore store(dir.path(), /*reset_corrupt=*/true);
  EXPECT_FALSE(fs::exists(file));
  EXPECT_EQ(slurp(dir.path() / "servo-42.json.corrupt-2"), "garbage");
  EXPECT_EQ(slurp(first_aside), "an older casualty");
  EXPECT_FALSE(store.load(42).has_value());
}

TEST(FileEepromStore, WriteFailureIsReportedAndKeepsTheOldFile) {
  TempDir dir;
  {
    FileEepromStore store(dir.path());
    store.save(9, {{"id", 1}});
  }
  FileEepromStore failing(dir.path(), false, std::make_shared<FullDiskOps>());
  EXPECT_THROW(failing.save(9, {{"id", 2}}), EepromStoreError);
  FileEepromStore reader(dir.path());
  EXPECT_EQ(reader.load(9), (EepromImage{{"id", 1}}));
}

// Kills the save at every step (open, write, fsync, close, rename, fsync dir)
// and checks that a restarted store reads exactly the old or the new image.
TEST(FileEepromStore, KilledWriteLeavesOldOrNewContent) {
  const EepromImage old_image{{"id", 1}, {"baud", 115200}};
  const EepromImage new_image{{"id", 2}, {"baud", 9600}, {"first_position_ddeg", 300}};
  int total_steps = -1;
  for (int kill_at = 0;; ++kill_at) {
    TempDir dir;
    {
      FileEepromStore store(dir.path());
      store.save(77, old_image);
    }
    auto ops = std::make_shared<KillingOps>(kill_at);
    bool killed = false;
    {
      FileEepromStore store(dir.path(), false, ops);
      try {
        store.save(77, new_image);
      } catch (const Killed&) {
        killed = true;
      }
    }
    FileEepromStore restarted(dir.path());
    auto loaded = restarted.load(77);
    ASSERT_TRUE(loaded.has_value()) << "kill at step " << kill_at;
    EXPECT_TRUE(*loaded == old_image || *loaded == new_image) << "kill at step " << kill_at;
    if (kill_at <= 4) {
      EXPECT_EQ(*loaded, old_image) << "before the rename the old content stays, step " << kill_at;
    }
    EXPECT_FALSE(fs::exists(dir.path() / "servo-77.json.tmp")) << "restart removes a leftover temp file";
    if (!killed) {
      EXPECT_EQ(*loaded, new_image);
      total_steps = kill_at;
      break;
    }
    ASSERT_LT(kill_at, 20) << "the write never finished";
  }
  EXPECT_EQ(total_steps, 6) << "open, write, fsync, close, rename, fsync dir";
}
