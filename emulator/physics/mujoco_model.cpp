// The one place MuJoCo models are compiled (2.2.2 API: the mjVFS struct is ~2 MB,
// so it lives on the heap) and the process-wide warning and error handlers.
#include "emulator/physics/mujoco_model.hpp"

#include <atomic>
#include <cstring>
#include <mutex>

#include "emulator/physics/servo_model.hpp"

namespace lss::physics {
namespace {

std::atomic<std::uint64_t> g_warning_count{0};
std::mutex g_warning_mutex;
std::string g_last_warning;

void on_mujoco_warning(const char* msg) {
  g_warning_count.fetch_add(1, std::memory_order_relaxed);
  std::lock_guard lock(g_warning_mutex);
  g_last_warning = msg != nullptr ? msg : "";
}

[[noreturn]] void on_mujoco_error(const char* msg) {
  throw MujocoFatalError(std::string("MuJoCo fatal error: ") + (msg != nullptr ? msg : "(no message)"));
}

struct VfsDeleter {
  void operator()(mjVFS* vfs) const {
    mj_deleteVFS(vfs);
    delete vfs;
  }
};

std::string error_text(const char* buffer) {
  std::string s(buffer);
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  // One line (errors are reported on one): MuJoCo's parser breaks its message.
  for (std::size_t at = s.find_first_of("\r\n"); at != std::string::npos; at = s.find_first_of("\r\n", at)) {
    const std::size_t end = s.find_first_not_of("\r\n ", at);
    s.replace(at, (end == std::string::npos ? s.size() : end) - at, " ");
  }
  return s.empty() ? std::string("unknown MuJoCo error") : s;
}

}  // namespace

void install_mujoco_warning_handler() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_warning = &on_mujoco_warning;
    mju_user_error = &on_mujoco_error;
  });
}

std::uint64_t mujoco_warning_count() { return g_warning_count.load(std::memory_order_relaxed); }

std::string last_mujoco_warning() {
  std::lock_guard lock(g_warning_mutex);
  return g_last_warning;
}

int data_warning_count(const mjData& d) {
  int n = 0;
  for (int i = 0; i < mjNWARNING; ++i) n += d.warning[i].number;
  return n;
}

ModelPtr load_mjcf_text(std::string_view xml, std::string_view name) {
  install_mujoco_warning_handler();
  const std::string file_name = "model.xml";
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  if (xml.size() > static_cast<std::size_t>(1) << 30) {
    throw PhysicsConfigError("MJCF " + std::string(name) + ": too large");
  }
  if (mj_makeEmptyFileVFS(vfs.get(), file_name.c_str(), static_cast<int>(xml.size())) != 0) {
    throw PhysicsConfigError("MJCF " + std::string(name) + ": cannot create the in-memory file");
  }
  const int index = mj_findFileVFS(vfs.get(), file_name.c_str());
  if (index < 0) throw PhysicsConfigError("MJCF " + std::string(name) + ": in-memory file lost");
  if (!xml.empty()) std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  char error[1024] = {0};
  mjModel* m = mj_loadXML(file_name.c_str(), vfs.get(), error, sizeof error);
  if (m == nullptr) throw PhysicsConfigError("MJCF " + std::string(name) + ": " + error_text(error));
  return ModelPtr(m);
}

ModelPtr load_mjcf_file(const std::string& path) {
  install_mujoco_warning_handler();
  char error[1024] = {0};
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
  if (m == nullptr) throw PhysicsConfigError("MJCF " + path + ": " + error_text(error));
  return ModelPtr(m);
}

}  // namespace lss::physics
