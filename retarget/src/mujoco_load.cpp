// MJCF text -> mjModel through MuJoCo's virtual file system.
#include "umf/retarget/mujoco_load.h"

#include <cstring>
#include <string>

#include "umf/motion/error.h"

namespace umf {

MjModelPtr mj_load_xml_text(const std::string& xml, const std::string& where) {
  // mjVFS holds fixed arrays (about 2 MB): keep it off the stack
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "umf_model.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0)
    fail(where, "MuJoCo: cannot create an in-memory file");
  const int index = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML(name, vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (m == nullptr) {
    std::string message(error);
    for (char& c : message)
      if (c == '\n') c = ' ';
    fail(where, "MuJoCo: " + message);
  }
  return MjModelPtr(m);
}

int mj_id(const mjModel& m, mjtObj type, const std::string& name) {
  return mj_name2id(&m, type, name.c_str());
}

}  // namespace umf
