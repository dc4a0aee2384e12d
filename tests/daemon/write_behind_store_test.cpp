// WriteBehindStore: save() returns while the disk write is still under way,
// load() sees the newest image at once, flush() waits for the disk, saves of
// one servo coalesce, a refused write is reported and retried, the destructor
// flushes, and images reach a real FileEepromStore. No sleeping: the gated fake
// is released by the test (bounded waits make a bug fail instead of hang).
#include "emulator/daemon/write_behind_store.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <future>
#include <stdexcept>
#include <string>
#include <vector>

#include "emulator/servo/eeprom_store.hpp"

namespace lss::daemon {
namespace {

using servo::EepromImage;

/// An inner store whose save() can be held at a gate and made to throw.
class GatedStore final : public servo::EepromStore {
 public:
  std::optional<EepromImage> load(std::uint32_t serial) override {
    auto it = disk.find(serial);
    if (it == disk.end()) return std::nullopt;
    return it->second;
  }
  void save(std::uint32_t serial, const EepromImage& image) override {
    if (hold) {
      entered.set_value();
      gate.wait_for(std::chrono::seconds(10));
      hold = false;
    }
    saves.push_back(image);
    if (refuse) throw std::runtime_error("disk full");
    disk[serial] = image;
  }
  std::map<std::uint32_t, EepromImage> disk;
  std::vector<EepromImage> saves;  ///< every image the writer handed over, in order
  std::atomic<bool> hold{false};
  std::atomic<bool> refuse{false};
  std::promise<void> entered;
  std::shared_future<void> gate;
};

TEST(WriteBehindStore, SaveReturnsBeforeTheDiskAndLoadSeesTheNewestImage) {
  GatedStore inner;
  std::promise<void> release;
  inner.gate = release.get_future().share();
  inner.hold = true;
  auto entered = inner.entered.get_future();
  WriteBehindStore store(inner, {});

  store.save(7, {{"id", 3}});  // returns although the inner save is held
  ASSERT_EQ(entered.wait_for(std::chrono::seconds(10)), std::future_status::ready);
  EXPECT_TRUE(inner.disk.empty());
  EXPECT_EQ(store.load(7), (EepromImage{{"id", 3}}));  // the firmware sees it at once (a RESET boots with it)

  // Coalescing: three more saves while the writer is busy become one write, the newest.
  store.save(7, {{"id", 4}});
  store.save(7, {{"id", 5}});
  store.save(7, {{"id", 6}});
  EXPECT_EQ(store.load(7), (EepromImage{{"id", 6}}));
  release.set_value();
  EXPECT_EQ(store.flush(), 0u);
  EXPECT_EQ(inner.disk.at(7), (EepromImage{{"id", 6}}));
  ASSERT_EQ(inner.saves.size(), 2u);
  EXPECT_EQ(inner.saves[0], (EepromImage{{"id", 3}}));
  EXPECT_EQ(inner.saves[1], (EepromImage{{"id", 6}}));
  EXPECT_EQ(store.writes(), 2u);
}

TEST(WriteBehindStore, LoadFallsThroughToTheInnerStore) {
  GatedStore inner;
  inner.disk[9] = {{"baud", 9600}};
  WriteBehindStore store(inner, {});
  EXPECT_EQ(store.load(9), (EepromImage{{"baud", 9600}}));
  EXPECT_EQ(store.load(10), std::nullopt);
}

TEST(WriteBehindStore, ARefusedWriteIsReportedKeptAndRetried) {
  GatedStore inner;
  inner.refuse = true;
  std::mutex m;
  std::vector<std::string> errors;
  WriteBehindStore store(inner, [&](std::uint32_t serial, const std::string& what) {
    std::lock_guard lock(m);
    errors.push_back(std::to_string(serial) + ": " + what);
  });
  store.save(5, {{"led", 2}});
  EXPECT_EQ(store.flush(), 1u);  // refused (once, or twice if the write ended before flush retried it)
  EXPECT_EQ(store.flush(), 1u);  // retried, refused again
  {
    std::lock_guard lock(m);
    ASSERT_GE(errors.size(), 2u);
    EXPECT_EQ(errors[0], "5: disk full");
  }
  EXPECT_GE(store.failures(), 2u);
  EXPECT_EQ(store.load(5), (EepromImage{{"led", 2}}));  // the session keeps it
  inner.refuse = false;
  EXPECT_EQ(store.flush(), 0u);  // the disk has room again: flush writes it
  EXPECT_EQ(inner.disk.at(5), (EepromImage{{"led", 2}}));
}

TEST(WriteBehindStore, TheDestructorFlushes) {
  GatedStore inner;
  {
    WriteBehindStore store(inner, {});
    for (std::int32_t i = 0; i < 50; ++i) store.save(static_cast<std::uint32_t>(i % 5), {{"id", i}});
  }
  ASSERT_EQ(inner.disk.size(), 5u);
  for (std::uint32_t s = 0; s < 5; ++s) EXPECT_EQ(inner.disk.at(s), (EepromImage{{"id", 45 + static_cast<int>(s)}}));
}

TEST(WriteBehindStore, ImagesReachAFileStoreThatANewDaemonReads) {
  const auto dir = std::filesystem::temp_directory_path() / ("lss-wb-test-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  {
    servo::FileEepromStore files(dir);
    WriteBehindStore store(files, {});
    store.save(12345678, {{"id", 17}, {"origin_ddeg", -50}});
    EXPECT_EQ(store.flush(), 0u);
  }
  servo::FileEepromStore again(dir);
  EXPECT_EQ(again.load(12345678), (EepromImage{{"id", 17}, {"origin_ddeg", -50}}));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace lss::daemon
