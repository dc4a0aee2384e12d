// WriteBehindStore: EEPROM images persisted on a writer thread (see the header).
#include "emulator/daemon/write_behind_store.hpp"

#include <pthread.h>

#include <exception>
#include <utility>

namespace lss::daemon {

WriteBehindStore::WriteBehindStore(servo::EepromStore& inner, ErrorFn on_error)
    : inner_(inner), on_error_(std::move(on_error)), writer_([this] { run(); }) {
  pthread_setname_np(writer_.native_handle(), "lss-eeprom");
}

WriteBehindStore::~WriteBehindStore() {
  {
    // What is pending gets written; images already refused (and reported) are not tried again.
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [this] { return pending_.empty() && !writing_; });
    stop_ = true;
  }
  cv_.notify_all();
  writer_.join();
}

std::optional<servo::EepromImage> WriteBehindStore::load(std::uint32_t serial) {
  {
    std::lock_guard lock(mutex_);
    if (auto it = newest_.find(serial); it != newest_.end()) return it->second;
  }
  std::lock_guard inner_lock(inner_mutex_);
  return inner_.load(serial);
}

void WriteBehindStore::save(std::uint32_t serial, const servo::EepromImage& image) {
  {
    std::lock_guard lock(mutex_);
    newest_[serial] = image;
    pending_[serial] = image;
    failed_.erase(serial);  // the new image supersedes a refused one
  }
  cv_.notify_all();
}

bool WriteBehindStore::write_one(std::uint32_t serial, const servo::EepromImage& image) {
  try {
    std::lock_guard inner_lock(inner_mutex_);
    inner_.save(serial, image);
    return true;
  } catch (const std::exception& e) {
    if (on_error_) on_error_(serial, e.what());
  } catch (...) {
    if (on_error_) on_error_(serial, "unknown error");
  }
  return false;
}

void WriteBehindStore::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    cv_.wait(lock, [this] { return stop_ || !pending_.empty(); });
    if (pending_.empty()) return;  // stop_ and nothing left
    std::map<std::uint32_t, servo::EepromImage> batch;
    batch.swap(pending_);
    writing_ = true;
    lock.unlock();
    std::map<std::uint32_t, servo::EepromImage> refused;
    std::uint64_t written = 0;
    for (auto& [serial, image] : batch) {
      if (write_one(serial, image)) ++written;
      else refused.emplace(serial, std::move(image));
    }
    lock.lock();
    writes_ += written;
    failures_ += refused.size();
    for (auto& [serial, image] : refused)
      if (!pending_.count(serial)) failed_[serial] = std::move(image);  // unless saved again meanwhile
    writing_ = false;
    cv_.notify_all();
  }
}

std::size_t WriteBehindStore::flush() {
  std::unique_lock lock(mutex_);
  // Refused images get one more try: the disk may have room again.
  for (auto& [serial, image] : failed_) pending_.try_emplace(serial, std::move(image));
  failed_.clear();
  cv_.notify_all();
  cv_.wait(lock, [this] { return pending_.empty() && !writing_; });
  return failed_.size();
}

std::uint64_t WriteBehindStore::writes() const {
  std::lock_guard lock(mutex_);
  return writes_;
}

std::uint64_t WriteBehindStore::failures() const {
  std::lock_guard lock(mutex_);
  return failures_;
}

}  // namespace lss::daemon
