// AsyncLineWriter: one mutex-protected buffer that the producer appends to and
// the writer thread swaps out and writes with write(2); deferred entries are
// marks in that buffer, formatted by the writer thread where they stand; their
// snapshots count against the bound until written.
#include "emulator/observe/line_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace lss::observe {

AsyncLineWriter::AsyncLineWriter(int fd, bool owns_fd, std::string name, std::size_t max_queued_bytes)
    : fd_(fd), owns_fd_(owns_fd), name_(std::move(name)), max_queued_bytes_(max_queued_bytes) {
  thread_ = std::thread([this] { run(); });
}

int AsyncLineWriter::open_output(const std::string& path) {
  if (path == "-") return STDERR_FILENO;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(path + ": " + std::strerror(errno));
  return fd;
}

std::shared_ptr<AsyncLineWriter> AsyncLineWriter::open(const std::string& path, std::size_t max_queued_bytes) {
  const int fd = open_output(path);
  return std::make_shared<AsyncLineWriter>(fd, path != "-", path == "-" ? "stderr" : path, max_queued_bytes);
}

AsyncLineWriter::~AsyncLineWriter() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  thread_.join();
  if (owns_fd_) ::close(fd_);
}

bool AsyncLineWriter::push(std::string_view line) {
  {
    std::lock_guard lock(mutex_);
    if (!error_.empty() || queued_.size() + deferred_bytes_ + line.size() + 1 > max_queued_bytes_) {
      ++dropped_;
      return false;
    }
    queued_.append(line);
    queued_ += '\n';
    ++queued_lines_;
    ++pushed_;
  }
  wake_.notify_one();
  return true;
}

std::size_t AsyncLineWriter::deferred_entry_bytes() { return 2 * sizeof(Deferred); }

bool AsyncLineWriter::push_deferred(std::shared_ptr<DeferredLines> source, std::uint64_t token, std::size_t lines,
                                    std::size_t bytes) {
  bytes += deferred_entry_bytes();
  {
    std::lock_guard lock(mutex_);
    if (!error_.empty() || queued_.size() + deferred_bytes_ + bytes > max_queued_bytes_) {
      ++dropped_;
      return false;
    }
    deferred_.push_back({queued_.size(), std::move(source), token, bytes});
    deferred_bytes_ += bytes;
    queued_lines_ += lines;
    pushed_ += lines;
  }
  wake_.notify_one();
  return true;
}

void AsyncLineWriter::count_dropped() {
  std::lock_guard lock(mutex_);
  ++dropped_;
}

void AsyncLineWriter::flush() {
  std::unique_lock lock(mutex_);
  const std::uint64_t target = pushed_;
  drained_.wait(lock, [&] { return done_ >= target; });
}

std::size_t AsyncLineWriter::held_bytes() const {
  std::lock_guard lock(mutex_);
  return queued_.size() + deferred_bytes_;
}

std::uint64_t AsyncLineWriter::dropped() const {
  std::lock_guard lock(mutex_);
  return dropped_;
}

std::uint64_t AsyncLineWriter::written() const {
  std::lock_guard lock(mutex_);
  return written_;
}

std::string AsyncLineWriter::error() const {
  std::lock_guard lock(mutex_);
  return error_;
}

void AsyncLineWriter::write_all(std::string_view data) {
  std::size_t off = 0;
  while (off < data.size()) {
    const ssize_t n = ::write(fd_, data.data() + off, data.size() - off);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      std::lock_guard lock(mutex_);
      if (error_.empty()) error_ = name_ + ": " + (n < 0 ? std::strerror(errno) : "write returned 0");
      return;
    }
    off += static_cast<std::size_t>(n);
  }
}

void AsyncLineWriter::run() {
  std::string batch;
  std::vector<Deferred> deferred;  // swapped with deferred_: both keep their capacity
  std::string formatted;
  for (;;) {
    std::size_t lines = 0;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || !queued_.empty() || !deferred_.empty(); });
      if (queued_.empty() && deferred_.empty() && stop_) return;
      batch.swap(queued_);
      queued_.clear();
      deferred.swap(deferred_);
      lines = queued_lines_;
      queued_lines_ = 0;
    }
    // Text up to each mark, then the mark's lines: the order they were pushed in.
    // A snapshot's bytes are given back once its lines are written (it is free then).
    std::size_t off = 0;
    for (Deferred& d : deferred) {
      if (d.offset > off) write_all(std::string_view(batch).substr(off, d.offset - off));
      off = d.offset;
      formatted.clear();
      d.source->format(d.token, formatted);
      d.source.reset();
      write_all(formatted);
      std::lock_guard lock(mutex_);
      deferred_bytes_ -= d.bytes;
    }
    write_all(std::string_view(batch).substr(off));
    deferred.clear();
    batch.clear();
    {
      std::lock_guard lock(mutex_);
      done_ += lines;
      if (error_.empty()) written_ += lines;
    }
    drained_.notify_all();
  }
}

}  // namespace lss::observe
