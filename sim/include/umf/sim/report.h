// The plausibility report of a scene: every metric of the kinematic scores (kinematic.h) and,
// when physics ran, of the tracking (physics.h), each against a threshold, and an overall
// verdict: "plausible" when every check passes, else "implausible" with the failed checks named.
//
// Thresholds (ReportThresholds) are set so that real captured motion passes (the CMU clip and
// the HumanML3D fixture; docs/BENCHMARKS.md "Plausibility" lists their figures) and motion that
// sinks, floats, slides, shakes or needs to be held up does not. They are per person means
// unless named max.
//
// Outputs: a JSON document (report_json), a text table (report_table) and per-frame CSV rows
// (write_frames_csv). Units as the names say: mm, m/s^3, body weights (ratio), seconds.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "umf/sim/kinematic.h"
#include "umf/sim/physics.h"

namespace umf {

struct ReportThresholds {
  double penetration_mm = 20.0;            // mean depth of the lowest body point under the ground
  double float_mm = 40.0;                  // mean height of the lowest body point over the ground
  double skate_ratio = 0.10;               // GMD foot-skating ratio
  double jitter = 600.0;                   // mean jerk, m/s^3
  double self_penetration_ratio = 0.2;     // frames with a body through a non-adjacent own body
  double retarget_error_mm = 30.0;         // mean site-to-joint distance
  double interperson_max_depth_mm = 60.0;  // deepest body of one person inside another's
  double residual_force_ratio = 0.40;      // physics: mean residual force / body weight
  double mpjpe_mm = 50.0;                  // physics: tracking error
};

struct ReportCheck {
  std::string name;  // "penetration_mm", "physics.residual_force_ratio", ...
  int person = -1;   // -1: the scene's
  double value = 0.0;
  double threshold = 0.0;  // value <= threshold passes (success: value 1 passes, threshold 1)
  bool pass = true;
  bool counts = true;  // false: reported only, outside the verdict (see make_report)
};

struct PlausibilityReport {
  std::string file;  // the scene scored
  KinematicScore kinematic;
  std::optional<PhysicsResult> physics;  // with --physics
  std::vector<ReportCheck> checks;
  bool plausible = true;
  std::vector<std::string> failed;  // "person 0: float_mm 52.1 > 40"
};

// Runs the checks of the thresholds over the scores. balance_outside_ratio is reported but not
// judged: the extrapolated centre of mass leaves the feet in every stride of a run (a corpus
// chase scores 1.0, the CMU clip 0.25), so as a check it would call all running implausible.
PlausibilityReport make_report(const std::string& file, KinematicScore kinematic,
                               std::optional<PhysicsResult> physics,
                               const ReportThresholds& thresholds = {});

// {"file", "num_frames", "fps", "persons": [{penetration_mm, float_mm, skate_ratio, skate_mm,
// jitter, balance_outside_ratio, retarget_error_mm, ..., "physics": {...}}], "scene": {...},
// "checks": [...], "verdict": "plausible" | "implausible", "failed": [...]}
nlohmann::ordered_json report_json(const PlausibilityReport& report);

// A table: one row per check (metric, person, value, threshold, pass / FAIL) and the verdict.
std::string report_table(const PlausibilityReport& report);

// One row per frame: frame, time_s, then per person p<i>_lowest_z_mm, p<i>_skating,
// p<i>_airborne, p<i>_balance_outside, p<i>_xcom_margin_mm, p<i>_self_depth_mm,
// p<i>_retarget_error_mm (and with physics p<i>_residual_force_n, p<i>_tracking_error_mm),
// then interperson_depth_mm (and interperson_force_n). Written to a temp file and renamed.
void write_frames_csv(const PlausibilityReport& report, const std::filesystem::path& path);

}  // namespace umf
