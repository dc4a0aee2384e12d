// FileEepromStore: atomic JSON files per servo serial (see eeprom_store.hpp).
#include "emulator/servo/eeprom_store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <limits>
#include <sstream>
#include <system_error>

#include <nlohmann/json.hpp>

namespace lss::servo {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kFormat = "lss-emu-eeprom";
constexpr int kVersion = 1;
constexpr std::string_view kPrefix = "servo-";
constexpr std::string_view kSuffix = ".json";
constexpr std::string_view kTempSuffix = ".tmp";

[[noreturn]] void throw_errno(const std::string& what) {
  throw std::system_error(errno, std::generic_category(), what);
}

class PosixFileOps final : public FileOps {
 public:
  int open_for_write(const fs::path& path) override {
    int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw_errno("open " + path.string());
    return fd;
  }
  void write_all(int fd, std::string_view data) override {
    while (!data.empty()) {
      ssize_t n = ::write(fd, data.data(), data.size());
      if (n < 0) {
        if (errno == EINTR) continue;
        throw_errno("write");
      }
      data.remove_prefix(static_cast<std::size_t>(n));
    }
  }
  void fsync(int fd) override {
    if (::fsync(fd) != 0) throw_errno("fsync");
  }
  void close(int fd) override {
    if (::close(fd) != 0) throw_errno("close");
  }
  void rename(const fs::path& from, const fs::path& to) override {
    if (::rename(from.c_str(), to.c_str()) != 0) throw_errno("rename " + from.string() + " -> " + to.string());
  }
  void fsync_dir(const fs::path& dir) override {
    int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) throw_errno("open directory " + dir.string());
    int rc = ::fsync(fd);
    int saved = errno;
    ::close(fd);
    if (rc != 0) {
      errno = saved;
      throw_errno("fsync directory " + dir.string());
    }
  }
};

/// The serial encoded in a file name `servo-<serial>.json`, if it is one.
std::optional<std::uint32_t> serial_of_name(const std::string& name) {
  if (name.size() <= kPrefix.size() + kSuffix.size()) return std::nullopt;
  if (name.compare(0, kPrefix.size(), kPrefix) != 0) return std::nullopt;
  if (name.compare(name.size() - kSuffix.size(), kSuffix.size(), kSuffix) != 0) return std::nullopt;
  std::string digits = name.substr(kPrefix.size(), name.size() - kPrefix.size() - kSuffix.size());
  if (digits.empty() || digits.size() > 10) return std::nullopt;
  std::uint64_t v = 0;
  for (char c : digits) {
    if (c < '0' || c > '9') return std::nullopt;
    v = v * 10 + static_cast<std::uint64_t>(c - '0');
  }
  if (v > std::numeric_limits<std::uint32_t>::max()) return std::nullopt;
  return static_cast<std::uint32_t>(v);
}

}  // namespace

EepromStoreError::EepromStoreError(fs::path file, const std::string& what)
    : std::runtime_error("EEPROM state file " + file.string() + ": " + what), file_(std::move(file)) {}

std::shared_ptr<FileOps> posix_file_ops() { return std::make_shared<PosixFileOps>(); }

FileEepromStore::FileEepromStore(fs::path dir, bool reset_corrupt, std::shared_ptr<FileOps> ops)
    : dir_(std::move(dir)), reset_corrupt_(reset_corrupt), ops_(std::move(ops)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw EepromStoreError(dir_, "cannot create state directory: " + ec.message());
  if (!fs::is_directory(dir_, ec)) throw EepromStoreError(dir_, "not a directory");
  for (const auto& entry : fs::directory_iterator(dir_, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() > kTempSuffix.size() &&
        name.compare(name.size() - kTempSuffix.size(), kTempSuffix.size(), kTempSuffix) == 0 &&
        serial_of_name(name.substr(0, name.size() - kTempSuffix.size()))) {
      // An interrupted write: the real file still holds the current content.
      fs::remove(entry.path(), ec);
      continue;
    }
    if (auto serial = serial_of_name(name)) read_file(entry.path(), *serial);
  }
  if (ec) throw EepromStoreError(dir_, "cannot list state directory: " + ec.message());
}

fs::path FileEepromStore::file_of(std::uint32_t serial) const {
  return dir_ / (std::string(kPrefix) + std::to_string(serial) + std::string(kSuffix));
}

std::optional<EepromImage> FileEepromStore::load(std::uint32_t serial) {
  return read_file(file_of(serial), serial);
}

std::optional<EepromImage> FileEepromStore::read_file(const fs::path& file, std::uint32_t serial) {
  std::error_code ec;
  if (!fs::exists(file, ec) && !ec) return std::nullopt;
  try {
    if (ec) throw EepromStoreError(file, "cannot stat: " + ec.message());
    std::ifstream in(file, std::ios::binary);
    if (!in) throw EepromStoreError(file, "cannot open for reading");
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) throw EepromStoreError(file, "read error");
    return decode(file, text.str(), serial);
  } catch (const EepromStoreError&) {
    if (!reset_corrupt_) throw;
    set_aside(file);
    return std::nullopt;
  }
}

void FileEepromStore::set_aside(const fs::path& file) {
  std::error_code ec;
  for (int n = 1; n < 10000; ++n) {
    fs::path aside = file;
    aside += ".corrupt-" + std::to_string(n);
    if (fs::exists(aside, ec)) continue;
    fs::rename(file, aside, ec);
    if (ec) throw EepromStoreError(file, "cannot set the corrupt file aside: " + ec.message());
    return;
  }
  throw EepromStoreError(file, "too many .corrupt-<n> files beside it");
}

std::string FileEepromStore::encode(std::uint32_t serial, const EepromImage& image) {
  nlohmann::ordered_json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["serial"] = serial;
  nlohmann::ordered_json values = nlohmann::ordered_json::object();
  for (const auto& [key, value] : image) values[key] = value;
  j["values"] = std::move(values);
  return j.dump(2) + "\n";
}

EepromImage FileEepromStore::decode(const fs::path& file, std::string_view text, std::uint32_t expected_serial) {
  nlohmann::json j = nlohmann::json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) throw EepromStoreError(file, "not valid JSON (truncated or corrupt)");
  if (!j.is_object()) throw EepromStoreError(file, "not a JSON object");
  auto format = j.find("format");
  if (format == j.end() || !format->is_string() || format->get<std::string>() != kFormat)
    throw EepromStoreError(file, "missing or wrong \"format\" (expected \"lss-emu-eeprom\")");
  auto version = j.find("version");
  if (version == j.end() || !version->is_number_integer() || version->get<std::int64_t>() != kVersion)
    throw EepromStoreError(file, "unsupported \"version\" (expected 1)");
  auto serial = j.find("serial");
  if (serial == j.end() || !serial->is_number_unsigned() || serial->get<std::uint64_t>() != expected_serial)
    throw EepromStoreError(file, "\"serial\" does not match the file name");
  auto values = j.find("values");
  if (values == j.end() || !values->is_object()) throw EepromStoreError(file, "missing \"values\" object");
  EepromImage image;
  for (auto it = values->begin(); it != values->end(); ++it) {
    const auto& v = it.value();
    if (!v.is_number_integer()) throw EepromStoreError(file, "value of \"" + it.key() + "\" is not an integer");
    std::int64_t x = v.get<std::int64_t>();
    if (x < std::numeric_limits<std::int32_t>::min() || x > std::numeric_limits<std::int32_t>::max())
      throw EepromStoreError(file, "value of \"" + it.key() + "\" is out of range");
    image[it.key()] = static_cast<std::int32_t>(x);
  }
  return image;
}

void FileEepromStore::save(std::uint32_t serial, const EepromImage& image) {
  const fs::path target = file_of(serial);
  fs::path temp = target;
  temp += kTempSuffix;
  const std::string text = encode(serial, image);
  try {
    int fd = ops_->open_for_write(temp);
    try {
      ops_->write_all(fd, text);
      ops_->fsync(fd);
    } catch (...) {
      try {
        ops_->close(fd);
      } catch (...) {
      }
      throw;
    }
    ops_->close(fd);
    ops_->rename(temp, target);
    ops_->fsync_dir(dir_);
  } catch (const std::system_error& e) {
    throw EepromStoreError(target, std::string("cannot write: ") + e.what());
  }
}

}  // namespace lss::servo
