// Physical validity of corpus clips: the criteria of the corpus issue in one check.
//
// Per person (metrics.h definitions; joints in W, Z-up, metres, ground at z = 0):
//   bone lengths constant               bone_length_range_max_m <= 1e-4 m
//   no joint below the ground           min_z_m >= -1e-6 m
//   planted feet stay put               planted_slide_mean_mm <= 2 mm per frame, a toe joint
//                                       counting as planted within 1 cm of its lowest height
//                                       in the clip (in two adjacent frames)
//   little foot skating                 skating_ratio <= 0.05 per clip (the corpus as a whole
//                                       must stay <= 0.10)
//   bounded jerk                        jitter_mean_m_per_s3 <= 700 m/s^3 (CMU walking measures
//                                       166, our runs with their flight phases up to ~600;
//                                       in-place actions stay far lower)
//   no jumps between frames             every joint slower than 15 m/s (a kicking foot reaches
//                                       about 10)
//   knees and elbows inside their range the angle between the two bones of a knee or an elbow
//                                       (0 = straight) at most 155 degrees
// Between persons: body capsules (metrics.h kBodyCapsules) at least 0.05 m apart, or 0.02 m
// when the clip declares intended contact: scene.source["contact_parts"] lists capsule kinds
// ("forearm", "upper_arm") that may touch the partner and are left out of the check.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "umf/motion/metrics.h"
#include "umf/motion/motion.h"

namespace umf::corpus {

struct ValidityLimits {
  double bone_range_m = 1e-4;
  double min_z_m = -1e-6;
  double planted_slide_mean_mm = 2.0;
  double skating_ratio = 0.05;
  double jitter_mean_m_per_s3 = 700.0;
  double joint_speed_m_per_s = 15.0;
  double max_limb_bend_deg = 155.0;
  double clearance_m = 0.05;          // without declared contact
  double contact_clearance_m = 0.02;  // with contact parts left out
};

struct ClipValidity {
  // worst over persons
  double bone_range_m = 0.0;
  double min_z_m = 0.0;
  double planted_slide_mean_mm = 0.0;
  double skating_ratio = 0.0;
  int64_t skating_frames = 0;  // summed over persons
  int64_t frame_pairs = 0;     // summed over persons: sum (T - 1)
  double jitter_mean_m_per_s3 = 0.0;
  double jitter_max_m_per_s3 = 0.0;  // reported, not limited: real landings peak high too
  double max_joint_speed_m_per_s = 0.0;
  double max_limb_bend_deg = 0.0;
  // between persons (+inf with one person)
  double min_clearance_m = 0.0;
  bool contact = false;  // contact parts were declared and left out
  std::vector<std::string> problems;  // one line per violated limit, empty when valid
  bool valid() const { return problems.empty(); }
};

// A planted toe joint is within this height of its lowest height in the clip (see
// lowest_toe_z): the "below 1 cm" with the floor at the lowest foot joint, as HumanML3D
// grounds its clips.
inline constexpr double kPlantedAboveLowest_m = 0.01;

// The lowest height of a toe joint (left_foot, right_foot) over the motion, metres.
double lowest_toe_z(const Motion& motion);

// The capsule kinds scene.source["contact_parts"] names; throws Error on an unknown kind.
std::vector<CapsuleKind> declared_contact_parts(const Scene& scene);

// The largest bend of a knee or an elbow over the motion, degrees (0 = straight limb).
double max_limb_bend_deg(const Motion& motion);

// Checks a clip against the limits. Throws Error when the scene itself is invalid.
ClipValidity clip_validity(const Scene& scene, const ValidityLimits& limits = {});

inline constexpr size_t kMaxReportedProblems = 1000;

// The check of every procedural clip of a corpus folder (scene source kind "umf-corpus"; real
// clips added with `umf corpus add` are counted, not checked: real motion capture has its own
// skating and jerk).
struct CorpusCheck {
  int64_t clips = 0;             // procedural clips checked
  int64_t real_clips = 0;        // other clips, not checked
  int64_t invalid_clips = 0;
  std::vector<std::string> problems;  // "<id>: <problem>", the first kMaxReportedProblems sorted
  double skating_ratio = 0.0;    // corpus-wide GMD ratio: skating frames / frame pairs
  ClipValidity worst;            // the worst value of each figure over the clips (no problems)
};

// Reads every clip listed in the splits and checks it, on `threads` threads (0: every core);
// progress(done, total) is called serialised. Throws Error when the folder is not a corpus.
CorpusCheck corpus_check(const std::filesystem::path& root, const ValidityLimits& limits = {},
                         int threads = 0,
                         const std::function<void(int64_t, int64_t)>& progress = nullptr);

}  // namespace umf::corpus
