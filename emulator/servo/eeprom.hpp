// EEPROM of one servo as the firmware sees it, and the storage it persists to.
// The parameter table (protocol/parameter_table.hpp) decides the keys; a store only
// keeps them safe.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

namespace lss::servo {

/// The configuration values of one servo, by key ("id", "baud", "origin_ddeg", ...).
/// A key that is absent is unset (e.g. no first position: "first_position_ddeg" absent).
using EepromImage = std::map<std::string, std::int32_t>;

/// Where servo EEPROMs live. Keyed by the servo's serial number (stable across ID changes).
class EepromStore {
 public:
  virtual ~EepromStore() = default;
  /// The stored image, or nullopt for a servo never written (factory fresh).
  virtual std::optional<EepromImage> load(std::uint32_t serial) = 0;
  /// Hands over the whole image to persist. A file store writes it atomically
  /// before returning; a write-behind store (emulator/daemon/write_behind_store)
  /// only records it and writes it on its own thread (its flush() waits for
  /// that), so a crash right after save() may lose the newest image.
  virtual void save(std::uint32_t serial, const EepromImage& image) = 0;
};

/// A store in memory (tests, and a daemon run without a state directory).
class MemoryEepromStore final : public EepromStore {
 public:
  std::optional<EepromImage> load(std::uint32_t serial) override {
    auto it = images_.find(serial);
    if (it == images_.end()) return std::nullopt;
    return it->second;
  }
  void save(std::uint32_t serial, const EepromImage& image) override { images_[serial] = image; }
  std::size_t size() const { return images_.size(); }

 private:
  std::map<std::uint32_t, EepromImage> images_;
};

}  // namespace lss::servo
