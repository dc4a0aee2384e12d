// The recorder (see recorder.hpp).
#include "emulator/observe/recorder.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace lss::observe {

namespace {
/// Queued text beyond which the bus's thread waits for the disk (a record must not lose lines).
constexpr std::size_t kMaxQueuedBytes = 16u << 20;
}  // namespace

struct Recorder::Tap final : bus::BusObserver {
  Recorder* recorder = nullptr;
  bus::Bus* bus = nullptr;
  std::size_t index = 0;
  std::uint64_t out_bytes = 0;
  std::uint32_t out_crc = 0;

  bus::EventMask events() const override { return bus::kInputEvents | bus::kByteEvents; }
  void on_input(const bus::BusInput& input, TimeUs at_us) override {
    recorder->write(input_line_body(input, at_us, index));
  }
  void on_bytes(bus::Direction dir, std::span<const std::uint8_t> bytes, TimeUs at_us) override {
    if (dir != bus::Direction::ServosToHost) return;
    out_bytes += bytes.size();
    out_crc = crc32(bytes, out_crc);
    recorder->write(output_line_body(bytes, at_us, index));
  }
};

Recorder::Recorder(const std::string& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw std::runtime_error("record = " + path + ": " + std::strerror(errno));
  writer_ = std::thread([this] { run_writer(); });
}

Recorder::~Recorder() {
  for (auto& t : taps_) t->bus->remove_observer(t.get());
  stop_writer();
}

void Recorder::add_bus(bus::Bus& bus, RecordedBus info) {
  auto tap = std::make_unique<Tap>();
  tap->recorder = this;
  tap->bus = &bus;
  tap->index = taps_.size();
  taps_.push_back(std::move(tap));
  header_.buses.push_back(std::move(info));
}

void Recorder::start(const nlohmann::json& options, std::uint64_t seed, const std::string& created) {
  header_.options = options;
  header_.seed = seed;
  header_.created = created;
  write(header_json(header_).dump(-1, ' ', true, nlohmann::json::error_handler_t::replace));
  started_ = true;
  for (auto& t : taps_) t->bus->add_observer(t.get());
}

std::string Recorder::finish() {
  if (finished_ || !started_) return error_;
  std::vector<RecordedEnd> ends;
  for (auto& t : taps_) {
    t->bus->remove_observer(t.get());
    ends.push_back({t->bus->now_us(), t->out_bytes, t->out_crc});
  }
  write(end_json(ends, lines_).dump());
  finished_ = true;
  stop_writer();
  std::lock_guard lock(mutex_);
  return error_;
}

std::uint64_t Recorder::out_bytes(std::size_t index) const { return taps_.at(index)->out_bytes; }
std::uint32_t Recorder::out_crc32(std::size_t index) const { return taps_.at(index)->out_crc; }

void Recorder::write(std::string body) {
  std::string line = seal_line(body, chain_);
  ++lines_;
  std::unique_lock lock(mutex_);
  cv_.wait(lock, [this] { return queue_.size() < kMaxQueuedBytes || stop_; });
  queue_ += line;
  cv_.notify_all();
}

void Recorder::run_writer() {
  std::unique_lock lock(mutex_);
  for (;;) {
    cv_.wait(lock, [this] { return !queue_.empty() || stop_; });
    if (queue_.empty() && stop_) return;
    std::string batch;
    batch.swap(queue_);
    cv_.notify_all();
    lock.unlock();
    const bool ok = std::fwrite(batch.data(), 1, batch.size(), file_) == batch.size() && std::fflush(file_) == 0;
    const int err = errno;
    lock.lock();
    if (!ok && error_.empty()) error_ = "record = " + path_ + ": " + std::strerror(err);
  }
}

void Recorder::stop_writer() {
  {
    std::lock_guard lock(mutex_);
    if (stop_ && !writer_.joinable()) return;
    stop_ = true;
  }
  cv_.notify_all();
  if (writer_.joinable()) writer_.join();
  if (file_) {
    if (std::fclose(file_) != 0 && error_.empty()) error_ = "record = " + path_ + ": " + std::strerror(errno);
    file_ = nullptr;
  }
}

}  // namespace lss::observe
