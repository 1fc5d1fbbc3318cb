// BVH import onto the SMPL-22 skeleton: profile detection, joint maps, resampling, frame
// conversion H -> W, scaling to metres, grounding.
//
// Each SMPL joint is a point on the source skeleton: p = (1 - t) * p[a] + t * p[b] for two source
// joints (or end sites) a and b, usually a joint and its child. A point between a joint and its
// child lies on the joint's bone, so it moves rigidly with that bone; but SMPL bones then join
// points on different source bones (CMU's lower back and three neck bones have no SMPL
// counterpart), so their lengths drift by up to ~4 cm over a clip. After resampling, the motion
// is therefore put on one rigid skeleton fitted to it (motion_rigidify), as HumanML3D does with
// its uniform skeleton: exporters, features and retargeting then see constant bone lengths, and a
// BVH export re-imports to the same joints.
//
// Heights below are above the source root in the rest pose, in metres, to compare with the SMPL
// targets (above the pelvis, from the HumanML3D skeleton): spine1 0.13, spine2 0.27, spine3 0.33,
// collars 0.44, shoulders 0.38 (below the collars in SMPL), neck 0.55, head 0.65.
//
// Profile "cmu": the CMU mocap skeleton (cgspeed BVH conversion, 31 joints, 120 Hz), in frame H;
// 1 unit = 0.056444 m (the ASF length unit of 0.45 inch). Its upper body is shorter than SMPL's
// (root to mid-head 0.48 m) and its neck is long (three bones), so points are chosen by anatomy.
//   SMPL joint     a             b              t     height  what it is
//   pelvis         Hips          -              0     0       root, 0.10 m above the hip joints
//   left_hip       LeftUpLeg     -              0    -0.10
//   spine1         LowerBack     Spine          0.75  0.09    lower back (LowerBack sits at Hips)
//   spine2         Spine         Spine1         0.75  0.20    mid back
//   spine3         Spine1        -              0     0.23    top of the thorax, clavicles start
//   neck           Neck1         -              0     0.33    mid-neck, just above the shoulders
//   head           Head          Head/End       0.5   0.48    mid-head (Head is the skull base)
//   left_collar    LeftShoulder  LeftArm        0.5   0.27    half way along the clavicle
//   left_shoulder  LeftArm       -              0     0.30
//   left_elbow     LeftForeArm   -              0
//   left_wrist     LeftHand      -              0
//   left_knee      LeftLeg       -              0
//   left_ankle     LeftFoot      -              0
//   left_foot      LeftToeBase   -              0             toe base
//   (right side: the same with Right*)
//
// Profile "mocap21": the 21-joint skeleton of assimp's Boxing_Toes.bvh (ZXY channels, 100 Hz,
// centimetres). Frame H as well: rest offsets put the left hip at +X, the toes at +Z and the spine
// at +Y, and the data keeps the feet below the head and the toes in front of the ankles. Its hip
// joints lie level with the root (12 cm to each side), so the pelvis goes to Ab, 8 cm above them,
// as in SMPL (pelvis 9 cm above the hip joints). Heights below are above Ab.
//   SMPL joint     a             b              t     height  what it is
//   pelvis         Ab            -              0     0
//   left_hip       LeftHip       -              0    -0.08
//   spine1         Ab            Chest          0.5   0.11
//   spine2         Chest         -              0     0.22
//   spine3         Chest         Neck           0.4   0.31
//   neck           Neck          -              0     0.45    base of the neck, shoulder level
//   head           Head          Head/End       0.5   0.64    mid-head (Head/End is the crown)
//   left_collar    LeftCollar    LeftShoulder   0.4   0.45    8 cm out along the clavicle
//   left_shoulder  LeftShoulder  -              0     0.45
//   left_elbow     LeftElbow     -              0
//   left_wrist     LeftWrist     -              0
//   left_knee      LeftKnee      -              0
//   left_ankle     LeftAnkle     -              0
//   left_foot      LeftToes      -              0             toe base
//   (right side: the same with Right*)
//
// Profile "smpl22": our own export (bvh_export.cpp): joint names kJointNames, metres, frame H;
// every joint maps to itself.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "umf/motion/bvh.h"
#include "umf/motion/kinematics.h"
#include "umf/motion/error.h"

namespace umf {
namespace {

using Eigen::Vector3d;

// SMPL joint = (1 - t) * p[a] + t * p[b]; b empty means the point is a itself.
struct MapEntry {
  std::string_view a;
  std::string_view b;
  double t = 0.0;
};

struct Profile {
  std::string_view name;
  double scale_m_per_unit;
  std::array<MapEntry, kNumJoints> map;  // SMPL joint order
};

constexpr double kCmuScale_m_per_unit = 0.056444;

const std::array<Profile, 2> kSourceProfiles = {{
    {"cmu",
     kCmuScale_m_per_unit,
     {{{"Hips", "", 0},
       {"LeftUpLeg", "", 0},
       {"RightUpLeg", "", 0},
       {"LowerBack", "Spine", 0.75},
       {"LeftLeg", "", 0},
       {"RightLeg", "", 0},
       {"Spine", "Spine1", 0.75},
       {"LeftFoot", "", 0},
       {"RightFoot", "", 0},
       {"Spine1", "", 0},
       {"LeftToeBase", "", 0},
       {"RightToeBase", "", 0},
       {"Neck1", "", 0},
       {"LeftShoulder", "LeftArm", 0.5},
       {"RightShoulder", "RightArm", 0.5},
       {"Head", "Head/End", 0.5},
       {"LeftArm", "", 0},
       {"RightArm", "", 0},
       {"LeftForeArm", "", 0},
       {"RightForeArm", "", 0},
       {"LeftHand", "", 0},
       {"RightHand", "", 0}}}},
    {"mocap21",
     0.01,
     {{{"Ab", "", 0},
       {"LeftHip", "", 0},
       {"RightHip", "", 0},
       {"Ab", "Chest", 0.5},
       {"LeftKnee", "", 0},
       {"RightKnee", "", 0},
       {"Chest", "", 0},
       {"LeftAnkle", "", 0},
       {"RightAnkle", "", 0},
       {"Chest", "Neck", 0.4},
       {"LeftToes", "", 0},
       {"RightToes", "", 0},
       {"Neck", "", 0},
       {"LeftCollar", "LeftShoulder", 0.4},
       {"RightCollar", "RightShoulder", 0.4},
       {"Head", "Head/End", 0.5},
       {"LeftShoulder", "", 0},
       {"RightShoulder", "", 0},
       {"LeftElbow", "", 0},
       {"RightElbow", "", 0},
       {"LeftWrist", "", 0},
       {"RightWrist", "", 0}}}},
}};

// Our own export: every SMPL joint is the BVH joint of the same name.
Profile smpl22_profile() {
  Profile p{"smpl22", 1.0, {}};
  for (int j = 0; j < kNumJoints; ++j) p.map[j] = {kJointNames[j], "", 0.0};
  return p;
}

// A map resolved against a clip: joint indices instead of names.
struct ResolvedEntry {
  int a = -1;
  int b = -1;  // -1: the point is a
  double t = 0.0;
};
using ResolvedMap = std::array<ResolvedEntry, kNumJoints>;

// Source names the profile needs that the clip lacks (in map order, without repeats).
std::vector<std::string_view> missing_joints(const BvhClip& clip, const Profile& profile) {
  std::vector<std::string_view> missing;
  auto check = [&](std::string_view name) {
    if (name.empty() || bvh_find_joint(clip, name)) return;
    if (std::find(missing.begin(), missing.end(), name) == missing.end()) missing.push_back(name);
  };
  for (const MapEntry& e : profile.map) {
    check(e.a);
    check(e.b);
  }
  return missing;
}

std::vector<Profile> all_profiles() {
  std::vector<Profile> profiles = {smpl22_profile()};
  profiles.insert(profiles.end(), kSourceProfiles.begin(), kSourceProfiles.end());
  return profiles;
}

// "lacks LeftUpLeg, LowerBack, Spine1, Neck1 and 12 more"
std::string describe_missing(const std::vector<std::string_view>& missing) {
  constexpr size_t kShown = 4;
  std::string s = "lacks ";
  for (size_t i = 0; i < std::min(missing.size(), kShown); ++i)
    s += (i ? ", " : "") + std::string(missing[i]);
  if (missing.size() > kShown) s += " and " + std::to_string(missing.size() - kShown) + " more";
  return s;
}

const Profile& detect(const BvhClip& clip, const std::vector<Profile>& profiles) {
  std::string why;
  for (const Profile& p : profiles) {
    const auto missing = missing_joints(clip, p);
    if (missing.empty()) return p;
    why += (why.empty() ? "" : "; ") + std::string(p.name) + " " + describe_missing(missing);
  }
  fail(clip.name, "unknown BVH skeleton (" + why + ")");
}

ResolvedMap resolve(const BvhClip& clip, const Profile& profile) {
  ResolvedMap m;
  for (int j = 0; j < kNumJoints; ++j) {
    const MapEntry& e = profile.map[j];
    m[j].a = *bvh_find_joint(clip, e.a);
    m[j].b = e.b.empty() ? -1 : *bvh_find_joint(clip, e.b);
    m[j].t = e.t;
  }
  return m;
}

// SMPL joint positions of every source frame, file units and frame: (F, 22).
std::vector<Vector3d> map_frames(const BvhClip& clip, const ResolvedMap& map) {
  std::vector<Vector3d> p_file(clip.num_frames * kNumJoints);
  for (int64_t f = 0; f < clip.num_frames; ++f) {
    const std::vector<Vector3d> p = bvh_fk_frame(clip, f);
    for (int j = 0; j < kNumJoints; ++j) {
      const ResolvedEntry& e = map[j];
      p_file[f * kNumJoints + j] = e.b < 0 ? p[e.a] : ((1.0 - e.t) * p[e.a] + e.t * p[e.b]).eval();
    }
  }
  return p_file;
}

// A clip from bvh_parse always passes; one assembled in code may not.
void check_clip(const BvhClip& clip) {
  if (clip.num_frames < 1 || clip.num_frames > kMaxFrames || !(clip.frame_time_s > 0.0) ||
      clip.values.size() != static_cast<size_t>(clip.num_frames * clip.num_channels))
    fail(clip.name, "inconsistent BVH clip: " + std::to_string(clip.num_frames) + " frames of " +
                        std::to_string(clip.num_channels) + " channels but " +
                        std::to_string(clip.values.size()) + " values");
  for (size_t j = 0; j < clip.joints.size(); ++j) {
    const BvhJoint& joint = clip.joints[j];
    if (joint.parent < -1 || joint.parent >= static_cast<int>(j) || joint.first_channel < 0 ||
        joint.first_channel + static_cast<int>(joint.channels.size()) > clip.num_channels)
      fail(clip.name, "inconsistent BVH clip: joint " + joint.name);
  }
}

void check_options(const BvhClip& clip, const BvhImportOptions& options, double scale) {
  if (!(options.fps > 0.0 && options.fps <= kMaxFps))
    fail(clip.name, "target fps " + std::to_string(options.fps) + " is outside (0, " +
                        std::to_string(kMaxFps) + "]");
  if (!(scale > 0.0 && std::isfinite(scale)))
    fail(clip.name, "scale " + std::to_string(scale) + " m per unit is not a positive number");
}

// Resamples (F, 22) source positions at times k / fps by linear interpolation, converts H -> W
// and scales to metres.
Motion resample_to_world(const BvhClip& clip, const std::vector<Vector3d>& p_file,
                         double source_fps, double fps, double scale_m_per_unit) {
  const int64_t F = clip.num_frames;
  const double duration_s = static_cast<double>(F - 1) / source_fps;
  // 1e-9 keeps the last frame when duration * fps is a whole number up to rounding
  const double last = std::floor(duration_s * fps + 1e-9);
  if (last + 1 > static_cast<double>(kMaxFrames))
    fail(clip.name, "resampling to " + std::to_string(fps) + " fps gives more than " +
                        std::to_string(kMaxFrames) + " frames");
  Motion motion(static_cast<int64_t>(last) + 1, fps);
  for (int64_t k = 0; k < motion.num_frames(); ++k) {
    const double u = static_cast<double>(k) * source_fps / fps;  // source frame, fractional
    const int64_t i = std::clamp<int64_t>(static_cast<int64_t>(std::floor(u)), 0, F - 1);
    const int64_t i1 = std::min(i + 1, F - 1);
    const double w = std::clamp(u - static_cast<double>(i), 0.0, 1.0);
    for (int j = 0; j < kNumJoints; ++j) {
      const Vector3d p_H = (1.0 - w) * p_file[i * kNumJoints + j] + w * p_file[i1 * kNumJoints + j];
      motion.joint(k, j) = (yup_to_zup(p_H) * scale_m_per_unit).cast<float>();
    }
  }
  return motion;
}

}  // namespace

std::string bvh_detect_profile(const BvhClip& clip) {
  return std::string(detect(clip, all_profiles()).name);
}

bool bvh_has_reference_frame(const BvhClip& clip) {
  if (clip.num_frames < 3) return false;
  auto all_rotations_whole = [&clip](int64_t f) {
    const double* values = clip.frame(f);
    for (const BvhJoint& joint : clip.joints)
      for (size_t c = 0; c < joint.channels.size(); ++c) {
        const BvhChannel channel = joint.channels[c];
        if (channel != BvhChannel::kXrotation && channel != BvhChannel::kYrotation &&
            channel != BvhChannel::kZrotation)
          continue;
        const double v = values[joint.first_channel + static_cast<int>(c)];
        if (std::abs(v - std::round(v)) > 1e-9) return false;
      }
    return true;
  };
  return all_rotations_whole(0) && !all_rotations_whole(1);
}

namespace {

// The clip without its frame 0.
BvhClip without_first_frame(const BvhClip& clip) {
  BvhClip trimmed = clip;
  trimmed.values.erase(trimmed.values.begin(), trimmed.values.begin() + clip.num_channels);
  trimmed.num_frames -= 1;
  return trimmed;
}

}  // namespace

BvhImportResult bvh_import(const BvhClip& source_clip, const BvhImportOptions& options) {
  check_clip(source_clip);
  const bool reference = bvh_has_reference_frame(source_clip);
  const BvhClip clip = reference ? without_first_frame(source_clip) : source_clip;
  const std::vector<Profile> profiles = all_profiles();
  const Profile& profile = detect(clip, profiles);
  BvhImportResult result;
  result.profile = std::string(profile.name);
  result.scale_m_per_unit = options.scale_m_per_unit.value_or(profile.scale_m_per_unit);
  result.source_fps = bvh_frame_rate_hz(clip);
  result.dropped_reference_frame = reference;
  check_options(clip, options, result.scale_m_per_unit);

  const std::vector<Vector3d> p_file = map_frames(clip, resolve(clip, profile));
  result.motion =
      resample_to_world(clip, p_file, result.source_fps, options.fps, result.scale_m_per_unit);
  // One rigid skeleton: the joint maps let bone lengths drift by centimetres (see the top).
  result.motion = motion_rigidify(result.motion);
  if (options.ground) motion_shift_z(result.motion, -motion_lowest_z(result.motion));
  motion_validate(result.motion, clip.name);
  return result;
}

Motion bvh_to_motion(const BvhClip& clip, const BvhImportOptions& options) {
  return bvh_import(clip, options).motion;
}

}  // namespace umf
