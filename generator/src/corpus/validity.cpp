// Physical validity of corpus clips (see validity.h).
#include "umf/generator/corpus/validity.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <set>

#include "parallel.h"
#include "umf/generator/data/dataset.h"
#include "umf/motion/error.h"

namespace umf::corpus {
namespace {

std::string format(const char* pattern, double value, double limit) {
  char buffer[160];
  std::snprintf(buffer, sizeof buffer, pattern, value, limit);
  return buffer;
}

// The angle between bone (a -> b) and bone (b -> c), degrees: 0 when the limb is straight.
double bend_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d u = (b - a).normalized(), v = (c - b).normalized();
  return std::acos(std::clamp(u.dot(v), -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
}

// The fastest any joint moves between two frames, m/s.
double max_joint_speed(const Motion& motion) {
  double fastest = 0.0;
  for (int64_t t = 0; t + 1 < motion.num_frames(); ++t)
    for (int j = 0; j < kNumJoints; ++j)
      fastest = std::max(fastest, (motion.joint_d(t + 1, j) - motion.joint_d(t, j)).norm());
  return fastest * motion.fps;
}

}  // namespace

double lowest_toe_z(const Motion& motion) {
  double lowest = std::numeric_limits<double>::infinity();
  for (int64_t t = 0; t < motion.num_frames(); ++t)
    for (int j : {kLeftFoot, kRightFoot}) lowest = std::min<double>(lowest, motion.joint(t, j).z());
  return lowest;
}

std::vector<CapsuleKind> declared_contact_parts(const Scene& scene) {
  std::vector<CapsuleKind> kinds;
  const auto it = scene.source.find("contact_parts");
  if (it == scene.source.end()) return kinds;
  if (!it->is_array()) throw Error("scene source contact_parts: expected an array of names");
  for (const auto& part : *it) {
    const std::string name = part.is_string() ? part.get<std::string>() : "";
    if (name == "forearm")
      kinds.push_back(CapsuleKind::kForearm);
    else if (name == "upper_arm")
      kinds.push_back(CapsuleKind::kUpperArm);
    else
      throw Error("scene source contact_parts: unknown part " + part.dump() +
                  " (expected \"forearm\" or \"upper_arm\")");
  }
  return kinds;
}

double max_limb_bend_deg(const Motion& motion) {
  static constexpr int kLimbs[4][3] = {{kLeftHip, kLeftKnee, kLeftAnkle},
                                       {kRightHip, kRightKnee, kRightAnkle},
                                       {kLeftShoulder, kLeftElbow, kLeftWrist},
                                       {kRightShoulder, kRightElbow, kRightWrist}};
  double worst = 0.0;
  for (int64_t t = 0; t < motion.num_frames(); ++t)
    for (const auto& limb : kLimbs)
      worst = std::max(worst, bend_deg(motion.joint_d(t, limb[0]), motion.joint_d(t, limb[1]),
                                       motion.joint_d(t, limb[2])));
  return worst;
}

ClipValidity clip_validity(const Scene& scene, const ValidityLimits& limits) {
  scene_validate(scene, "clip_validity");
  ClipValidity v;
  v.min_z_m = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < scene.people.size(); ++i) {
    const Motion& motion = scene.people[i];
    // HumanML3D puts the floor at the lowest foot joint; our toe joints rest 3.5 cm (times the
    // height factor) above a physical floor, so "planted" is within 1 cm of the toe's lowest
    MetricsOptions options;
    options.planted_height_m = std::max(0.0, lowest_toe_z(motion) + kPlantedAboveLowest_m);
    const MotionMetrics m = motion_metrics(motion, options);
    v.bone_range_m = std::max(v.bone_range_m, m.bone_length_range_max_m);
    v.min_z_m = std::min(v.min_z_m, m.min_z_m);
    v.planted_slide_mean_mm = std::max(v.planted_slide_mean_mm, m.planted_slide_mean_mm);
    v.skating_ratio = std::max(v.skating_ratio, m.skating_ratio);
    v.skating_frames += m.skating_frames;
    v.frame_pairs += std::max<int64_t>(0, motion.num_frames() - 1);
    v.jitter_mean_m_per_s3 = std::max(v.jitter_mean_m_per_s3, m.jitter_mean_m_per_s3);
    v.jitter_max_m_per_s3 = std::max(v.jitter_max_m_per_s3, m.jitter_max_m_per_s3);
    v.max_limb_bend_deg = std::max(v.max_limb_bend_deg, max_limb_bend_deg(motion));
    v.max_joint_speed_m_per_s = std::max(v.max_joint_speed_m_per_s, max_joint_speed(motion));
  }
  SeparationOptions separation;
  separation.exclude_kinds = declared_contact_parts(scene);
  v.contact = !separation.exclude_kinds.empty();
  v.min_clearance_m = scene.people.size() > 1 ? scene_separation(scene, separation).min_clearance_m
                                              : std::numeric_limits<double>::infinity();

  auto check = [&v](bool ok, const std::string& problem) {
    if (!ok) v.problems.push_back(problem);
  };
  check(v.bone_range_m <= limits.bone_range_m,
        format("bone length varies by %.3g m (limit %.3g)", v.bone_range_m, limits.bone_range_m));
  check(v.min_z_m >= limits.min_z_m,
        format("a joint is %.3g m below the ground (limit %.3g)", -v.min_z_m, -limits.min_z_m));
  check(v.planted_slide_mean_mm <= limits.planted_slide_mean_mm,
        format("planted feet slide %.3g mm per frame (limit %.3g)", v.planted_slide_mean_mm,
               limits.planted_slide_mean_mm));
  check(v.skating_ratio <= limits.skating_ratio,
        format("foot-skating ratio %.3g (limit %.3g)", v.skating_ratio, limits.skating_ratio));
  check(v.jitter_mean_m_per_s3 <= limits.jitter_mean_m_per_s3,
        format("mean jerk %.4g m/s^3 (limit %.4g)", v.jitter_mean_m_per_s3,
               limits.jitter_mean_m_per_s3));
  check(v.max_joint_speed_m_per_s <= limits.joint_speed_m_per_s,
        format("a joint moves at %.3g m/s between two frames (limit %.3g)",
               v.max_joint_speed_m_per_s, limits.joint_speed_m_per_s));
  check(v.max_limb_bend_deg <= limits.max_limb_bend_deg,
        format("a knee or elbow bends %.4g degrees (limit %.4g)", v.max_limb_bend_deg,
               limits.max_limb_bend_deg));
  const double clearance = v.contact ? limits.contact_clearance_m : limits.clearance_m;
  check(v.min_clearance_m >= clearance,
        format("persons come %.3g m close (limit %.3g)", v.min_clearance_m, clearance));
  return v;
}

namespace {

// Folds one clip's figures into the running worst.
void fold_worst(ClipValidity& worst, const ClipValidity& v) {
  worst.bone_range_m = std::max(worst.bone_range_m, v.bone_range_m);
  worst.min_z_m = std::min(worst.min_z_m, v.min_z_m);
  worst.planted_slide_mean_mm = std::max(worst.planted_slide_mean_mm, v.planted_slide_mean_mm);
  worst.skating_ratio = std::max(worst.skating_ratio, v.skating_ratio);
  worst.skating_frames += v.skating_frames;
  worst.frame_pairs += v.frame_pairs;
  worst.jitter_mean_m_per_s3 = std::max(worst.jitter_mean_m_per_s3, v.jitter_mean_m_per_s3);
  worst.jitter_max_m_per_s3 = std::max(worst.jitter_max_m_per_s3, v.jitter_max_m_per_s3);
  worst.max_joint_speed_m_per_s = std::max(worst.max_joint_speed_m_per_s, v.max_joint_speed_m_per_s);
  worst.max_limb_bend_deg = std::max(worst.max_limb_bend_deg, v.max_limb_bend_deg);
  worst.min_clearance_m = std::min(worst.min_clearance_m, v.min_clearance_m);
}

}  // namespace

CorpusCheck corpus_check(const std::filesystem::path& root, const ValidityLimits& limits,
                         int threads, const std::function<void(int64_t, int64_t)>& progress) {
  if (data::detect_dataset(root) != data::DatasetKind::kCorpus)
    throw Error(root.string() + ": not a umf corpus folder (motions/ and texts/)");
  // every listed clip once, in split order
  std::vector<std::pair<const data::DatasetIndex*, size_t>> clips;
  std::vector<data::DatasetIndex> indexes;
  std::set<std::string> seen;
  for (const char* split : {"train", "val", "test"})
    if (std::filesystem::exists(root / (std::string(split) + ".txt")))
      indexes.push_back(data::dataset_open(root, split));
  for (const data::DatasetIndex& index : indexes)
    for (size_t i = 0; i < index.ids.size(); ++i)
      if (seen.insert(index.ids[i]).second) clips.emplace_back(&index, i);

  CorpusCheck check;
  check.worst.min_z_m = check.worst.min_clearance_m = std::numeric_limits<double>::infinity();
  std::vector<std::string> problems;
  std::mutex mutex;  // guards check, problems, done and the progress callback
  int64_t done = 0;
  parallel_for(static_cast<int64_t>(clips.size()), threads, [&](int64_t k) {
    const data::DatasetIndex& index = *clips[k].first;
    const size_t i = clips[k].second;
    const Scene scene = data::dataset_clip(index, i);
    const bool procedural = scene.source.value("kind", std::string()) == "umf-corpus";
    const ClipValidity v = procedural ? clip_validity(scene, limits) : ClipValidity{};
    std::lock_guard<std::mutex> lock(mutex);
    if (procedural) {
      ++check.clips;
      fold_worst(check.worst, v);
      if (!v.valid()) ++check.invalid_clips;
      for (const std::string& problem : v.problems)
        problems.push_back(index.ids[i] + ": " + problem);
    } else {
      ++check.real_clips;
    }
    ++done;
    if (progress) progress(done, static_cast<int64_t>(clips.size()));
  });
  std::sort(problems.begin(), problems.end());  // the same report whatever the thread timing
  if (problems.size() > kMaxReportedProblems) problems.resize(kMaxReportedProblems);
  check.problems = std::move(problems);
  check.skating_ratio = check.worst.frame_pairs > 0 ? double(check.worst.skating_frames) /
                                                          double(check.worst.frame_pairs)
                                                    : 0.0;
  return check;
}

}  // namespace umf::corpus
