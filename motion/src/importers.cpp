// HumanML3D and InterHuman importers (see importers.h).
#include "umf/motion/importers.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "umf/motion/error.h"
#include "umf/motion/io.h"
#include "umf/motion/npy.h"

namespace umf {
namespace {

// Splits on '#'; HumanML3D lines have exactly four fields.
std::vector<std::string> split_hash(std::string_view line) {
  std::vector<std::string> fields;
  size_t start = 0;
  while (true) {
    const size_t hash = line.find('#', start);
    fields.emplace_back(line.substr(start, hash == std::string_view::npos ? line.npos : hash - start));
    if (hash == std::string_view::npos) return fields;
    start = hash + 1;
  }
}

double parse_seconds(const std::string& field, const std::string& where) {
  try {
    size_t used = 0;
    const double value = std::stod(field, &used);
    if (used != field.size() || !std::isfinite(value) || value < 0) throw std::invalid_argument("");
    return value;
  } catch (const std::exception&) {
    fail(where, "bad time '" + field + "' (expected seconds >= 0)");
  }
}

std::string trim(std::string_view s) {
  const size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r\n");
  return std::string(s.substr(b, e - b + 1));
}

// Plain captions: one per non-empty line (InterHuman annotations, user prompt files).
std::vector<std::string> read_caption_lines(const std::filesystem::path& path) {
  const std::string text = read_file_text(path);
  std::vector<std::string> captions;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    const std::string caption = trim(line);
    if (!caption.empty()) captions.push_back(caption);
  }
  if (captions.empty()) fail(path.string(), "no captions in the file");
  return captions;
}

// Checks an array is (T, 22, 3) with T in range.
void check_joint_array(const NpyArray& a, const std::string& where) {
  auto shape_text = [&a] {
    std::string s = "(";
    for (size_t i = 0; i < a.shape.size(); ++i) s += (i ? ", " : "") + std::to_string(a.shape[i]);
    return s + (a.shape.size() == 1 ? ",)" : ")");
  };
  if (a.shape.size() != 3 || a.shape[1] != kNumJoints || a.shape[2] != 3)
    fail(where, "expected joints of shape (T, 22, 3), got " + shape_text());
  if (a.shape[0] < 1) fail(where, "zero frames");
  if (a.shape[0] > kMaxFrames)
    fail(where, std::to_string(a.shape[0]) + " frames, more than the limit of " +
                    std::to_string(kMaxFrames));
}

}  // namespace

std::vector<Caption> humanml3d_parse_captions(std::string_view text, const std::string& name) {
  std::vector<Caption> captions;
  int line_number = 0;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t end = std::min(text.find('\n', start), text.size());
    const std::string line = trim(text.substr(start, end - start));
    start = end + 1;
    ++line_number;
    if (line.empty()) continue;
    const std::string where = name + ": line " + std::to_string(line_number);
    const std::vector<std::string> fields = split_hash(line);
    if (fields.size() != 4)
      fail(where, "expected 'caption#tokens#start#end', got " + std::to_string(fields.size()) +
                      " '#'-separated fields");
    Caption caption;
    caption.text = trim(fields[0]);
    if (caption.text.empty()) fail(where, "empty caption");
    caption.start_s = parse_seconds(trim(fields[2]), where);
    caption.end_s = parse_seconds(trim(fields[3]), where);
    if (caption.end_s < caption.start_s) fail(where, "caption ends before it starts");
    captions.push_back(std::move(caption));
  }
  if (captions.empty()) fail(name, "no captions in the file");
  return captions;
}

Scene import_humanml3d(const std::filesystem::path& joints_path,
                       const std::optional<std::filesystem::path>& texts_path) {
  const std::string where = joints_path.string();
  const NpyArray a = npy_read(joints_path);
  check_joint_array(a, where);

  Motion motion(a.shape[0], kHumanMl3dFps);
  for (int64_t t = 0; t < motion.num_frames(); ++t) {
    for (int j = 0; j < kNumJoints; ++j) {
      const double* p_H = &a.data[(t * kNumJoints + j) * 3];
      motion.joint(t, j) = yup_to_zup({p_H[0], p_H[1], p_H[2]}).cast<float>();
    }
  }

  Scene scene;
  scene.people.push_back(std::move(motion));
  scene.source = {{"kind", "humanml3d"}, {"path", where}, {"source_fps", kHumanMl3dFps}};
  if (texts_path) {
    const std::vector<Caption> captions =
        humanml3d_parse_captions(read_file_text(*texts_path), texts_path->string());
    nlohmann::json spans = nlohmann::json::array();
    for (const Caption& c : captions) {
      scene.texts.push_back(c.text);
      spans.push_back({c.start_s, c.end_s});
    }
    scene.source["texts_path"] = texts_path->string();
    scene.source["caption_spans_s"] = spans;
  }
  scene_validate(scene, where);
  return scene;
}

Eigen::Vector3d interhuman_raw_to_world(const Eigen::Vector3d& p_raw) {
  const Eigen::Vector3d p_H(p_raw.x(), p_raw.z(), -p_raw.y());
  return yup_to_zup(p_H);
}

Scene import_interhuman(const std::vector<std::filesystem::path>& person_paths,
                        const std::optional<std::filesystem::path>& texts_path) {
  if (person_paths.empty() || person_paths.size() > 2)
    throw Error("interhuman: expected one or two person files, got " +
                std::to_string(person_paths.size()));
  Scene scene;
  nlohmann::json paths = nlohmann::json::array();
  for (const auto& path : person_paths) {
    const std::string where = path.string();
    const NpyArray a = npy_read(path);
    if (a.shape.size() != 2 || a.shape[1] != kInterHumanColumns)
      fail(where, "expected an InterHuman person array of shape (T, 492)");
    if (a.shape[0] < 1) fail(where, "zero frames");
    if (a.shape[0] > kMaxFrames) fail(where, "too many frames");
    if (!scene.people.empty() && a.shape[0] != scene.num_frames())
      fail(where, "has " + std::to_string(a.shape[0]) + " frames, the first person has " +
                      std::to_string(scene.num_frames()));
    Motion motion(a.shape[0], kInterHumanFps);
    for (int64_t t = 0; t < motion.num_frames(); ++t) {
      for (int j = 0; j < kNumJoints; ++j) {
        const double* p = &a.data[t * kInterHumanColumns + j * 3];
        motion.joint(t, j) = interhuman_raw_to_world({p[0], p[1], p[2]}).cast<float>();
      }
    }
    scene.people.push_back(std::move(motion));
    paths.push_back(where);
  }
  const double shift_m = scene_ground(scene);
  scene.source = {{"kind", "interhuman"}, {"paths", paths}, {"source_fps", kInterHumanFps},
                  {"ground_shift_m", shift_m}};
  if (texts_path) {
    scene.texts = read_caption_lines(*texts_path);
    scene.source["texts_path"] = texts_path->string();
  }
  scene_validate(scene, person_paths.front().string());
  return scene;
}

Scene import_bvh(const std::filesystem::path& path, const BvhImportOptions& options) {
  const BvhClip clip = bvh_read(path);
  BvhImportResult result = bvh_import(clip, options);
  Scene scene;
  scene.people.push_back(std::move(result.motion));
  scene.source = {{"kind", "bvh"},
                  {"path", path.string()},
                  {"profile", result.profile},
                  {"scale_m_per_unit", result.scale_m_per_unit},
                  {"source_fps", result.source_fps},
                  {"source_frames", clip.num_frames},
                  {"dropped_reference_frame", result.dropped_reference_frame},
                  {"grounded", options.ground}};
  scene_validate(scene, path.string());
  return scene;
}

double scene_ground(Scene& scene) {
  float lowest = std::numeric_limits<float>::infinity();
  for (const Motion& m : scene.people) lowest = std::min(lowest, motion_lowest_z(m));
  if (!std::isfinite(lowest)) return 0.0;
  for (Motion& m : scene.people) motion_shift_z(m, -lowest);
  return -static_cast<double>(lowest);
}

}  // namespace umf
