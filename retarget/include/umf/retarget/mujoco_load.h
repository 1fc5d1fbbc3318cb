// Loading MJCF text into MuJoCo without touching the file system (MuJoCo's virtual file system),
// with owning pointers for mjModel and mjData.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>

namespace umf {

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

// Compiles an MJCF document given as text. Throws Error("<where>: MuJoCo: <its message>") when
// MuJoCo rejects it.
MjModelPtr mj_load_xml_text(const std::string& xml, const std::string& where);

// Id of a named object (mjOBJ_BODY, mjOBJ_SITE, ...) or -1.
int mj_id(const mjModel& m, mjtObj type, const std::string& name);

}  // namespace umf
