// RAII ownership of MuJoCo's mjModel/mjData, the one place that loads a model
// (from memory through a heap mjVFS, or from a file), the warning handler that
// counts every MuJoCo warning so tests can fail on any, and the error handler
// that turns MuJoCo's fatal errors (by default: exit(1)) into an exception.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

#include <mujoco/mujoco.h>

namespace lss::physics {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
/// Owning handle of an mjModel.
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
/// Owning handle of an mjData.
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

/// Compiles MJCF text held in memory; `name` appears in errors. Throws PhysicsConfigError
/// with MuJoCo's message on a bad model.
ModelPtr load_mjcf_text(std::string_view xml, std::string_view name);
/// Compiles an MJCF file (relative mesh/include paths resolve next to it).
ModelPtr load_mjcf_file(const std::string& path);

/// A fatal MuJoCo error (mju_error) raised inside a MuJoCo call. The mjData of that
/// call is unusable afterwards; the daemon reports it and shuts down cleanly.
class MujocoFatalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Installs the process-wide MuJoCo handlers (idempotent, thread-safe): warnings
/// are counted (mujoco_warning_count), fatal errors throw MujocoFatalError
/// instead of exiting the process. MuJoCo's compiler still reports its own
/// errors as load errors (it swaps the handler while compiling).
void install_mujoco_warning_handler();
/// Warnings MuJoCo reported through mju_warning since the process started.
std::uint64_t mujoco_warning_count();
/// The text of the last such warning ("" if none).
std::string last_mujoco_warning();

/// Sum of d->warning[i].number over every warning kind (bad qacc, constraint full ...).
int data_warning_count(const mjData& d);

}  // namespace lss::physics
