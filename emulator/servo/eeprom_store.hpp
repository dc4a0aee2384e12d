// EEPROM persistence in a state directory: one JSON file per servo serial,
// written atomically (temp file, fsync, rename, fsync of the directory), so a
// crash at any point leaves either the old or the new content. A corrupt file
// is never silently discarded. File system calls go through a small seam
// (FileOps) so tests can "kill" a write at every step.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "emulator/servo/eeprom.hpp"

namespace lss::servo {

/// A state file that cannot be read or parsed; what() names the file.
class EepromStoreError : public std::runtime_error {
 public:
  EepromStoreError(std::filesystem::path file, const std::string& what);
  /// The offending file.
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
};

/// The file system operations an atomic write needs. Every call throws
/// std::system_error on failure. The default implementation is POSIX.
class FileOps {
 public:
  virtual ~FileOps() = default;
  /// Creates/truncates `path` for writing (mode 0644); returns a descriptor.
  virtual int open_for_write(const std::filesystem::path& path) = 0;
  /// Writes all of `data` to `fd`.
  virtual void write_all(int fd, std::string_view data) = 0;
  /// Flushes `fd` to stable storage.
  virtual void fsync(int fd) = 0;
  /// Closes `fd`.
  virtual void close(int fd) = 0;
  /// Atomically replaces `to` with `from`.
  virtual void rename(const std::filesystem::path& from, const std::filesystem::path& to) = 0;
  /// Flushes the directory entry table of `dir`.
  virtual void fsync_dir(const std::filesystem::path& dir) = 0;
};

/// The real POSIX file system.
std::shared_ptr<FileOps> posix_file_ops();

/// Servo EEPROMs as files `<dir>/servo-<serial>.json`.
///
/// File format (version 1):
///   {"format": "lss-emu-eeprom", "version": 1, "serial": 12345678,
///    "values": {"id": 5, "baud": 115200, ...}}
/// Keys and values are the firmware's (integers only).
class FileEepromStore final : public EepromStore {
 public:
  /// Creates `dir` if needed and validates every servo file in it. A corrupt
  /// or unreadable file throws EepromStoreError naming it, unless
  /// reset_corrupt is true: then it is renamed to `<file>.corrupt-<n>` (first
  /// free n) and the servo starts factory fresh. Leftover temp files of an
  /// interrupted write are removed (they never hold the current content).
  explicit FileEepromStore(std::filesystem::path dir, bool reset_corrupt = false,
                           std::shared_ptr<FileOps> ops = posix_file_ops());

  std::optional<EepromImage> load(std::uint32_t serial) override;
  /// Writes atomically; throws EepromStoreError if the file system refuses.
  void save(std::uint32_t serial, const EepromImage& image) override;

  /// The file of one serial.
  std::filesystem::path file_of(std::uint32_t serial) const;
  const std::filesystem::path& dir() const { return dir_; }

  /// Serialises an image the way it is stored (exposed for tests).
  static std::string encode(std::uint32_t serial, const EepromImage& image);
  /// Parses stored text; throws EepromStoreError(file, reason) on any defect.
  static EepromImage decode(const std::filesystem::path& file, std::string_view text,
                            std::uint32_t expected_serial);

 private:
  std::optional<EepromImage> read_file(const std::filesystem::path& file, std::uint32_t serial);
  void set_aside(const std::filesystem::path& file);

  std::filesystem::path dir_;
  bool reset_corrupt_;
  std::shared_ptr<FileOps> ops_;
};

}  // namespace lss::servo
