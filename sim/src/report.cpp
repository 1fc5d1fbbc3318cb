// Checks, verdict, JSON, table and CSV of a scene's plausibility scores (report.h).
#include "umf/sim/report.h"

#include <cstdio>
#include <sstream>

#include "umf/motion/io.h"

namespace umf {
namespace {

// "<text><i><suffix>" built by appending (GCC 12 warns falsely, -Wrestrict, on
// "literal" + std::to_string(i) + ...).
std::string numbered(const char* text, int64_t i, const char* suffix) {
  std::string s = text;
  s += std::to_string(i);
  s += suffix;
  return s;
}

std::string fmt(double v, int digits = 3) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), "%.*g", digits, v);
  return buf;
}

void add_check(PlausibilityReport& r, const std::string& name, int person, double value,
               double threshold) {
  ReportCheck c{name, person, value, threshold, value <= threshold};
  if (!c.pass) {
    r.plausible = false;
    std::string what = person >= 0 ? numbered("person ", person, ": ") : "scene: ";
    what += name;
    what += ' ';
    what += fmt(value);
    what += " > ";
    what += fmt(threshold);
    r.failed.push_back(std::move(what));
  }
  r.checks.push_back(std::move(c));
}

void physics_checks(PlausibilityReport& r, const ReportThresholds& th) {
  const PhysicsResult& p = *r.physics;
  for (size_t i = 0; i < p.persons.size(); ++i) {
    const PersonPhysicsScore& s = p.persons[i];
    const int person = static_cast<int>(i);
    if (p.assisted) {
      add_check(r, "physics.residual_force_ratio", person, s.residual_force_ratio,
                th.residual_force_ratio);
    } else {
      ReportCheck c{"physics.success", person, s.success ? 1.0 : 0.0, 1.0, s.success};
      if (!s.success) {
        r.plausible = false;
        std::string what = numbered("person ", person, ": physics.success false (fell at ");
        what += fmt(s.survival_s);
        what += " s)";
        r.failed.push_back(std::move(what));
      }
      r.checks.push_back(c);
    }
    add_check(r, "physics.mpjpe_mm", person, s.mpjpe_mm, th.mpjpe_mm);
  }
}

nlohmann::ordered_json physics_json(const PhysicsResult& p, size_t i) {
  const PersonPhysicsScore& s = p.persons[i];
  nlohmann::ordered_json j;
  j["assisted"] = p.assisted;
  j["residual_force_ratio"] = s.residual_force_ratio;
  j["residual_force_peak_ratio"] = s.residual_force_peak_ratio;
  j["residual_up_ratio"] = s.residual_up_ratio;
  j["residual_down_ratio"] = s.residual_down_ratio;
  j["residual_horizontal_ratio"] = s.residual_horizontal_ratio;
  j["residual_torque_nm"] = s.residual_torque_mean_nm;
  j["residual_torque_peak_nm"] = s.residual_torque_peak_nm;
  j["mpjpe_mm"] = s.mpjpe_mm;
  j["mpjpe_max_mm"] = s.mpjpe_max_mm;
  if (!p.assisted) {
    j["success"] = s.success;
    j["survival_s"] = s.survival_s;
  }
  j["contact_force_peak_n"] = s.contact_force_peak_n;
  j["ground_lift_mm"] = 1e3 * s.ground_lift_m;
  j["mass_kg"] = s.mass_kg;
  return j;
}

nlohmann::ordered_json person_json(const PlausibilityReport& r, size_t i) {
  const PersonKinematicScore& k = r.kinematic.persons[i];
  nlohmann::ordered_json j;
  j["penetration_mm"] = k.penetration_mm;
  j["penetration_max_mm"] = k.penetration_max_mm;
  j["float_mm"] = k.float_mm;
  j["float_max_mm"] = k.float_max_mm;
  j["skate_ratio"] = k.skate_ratio;
  j["skate_mm"] = k.skate_mm;
  j["jitter"] = k.jitter;
  j["jitter_max"] = k.jitter_max;
  j["balance_outside_ratio"] = k.balance_outside_ratio;
  j["self_penetration_ratio"] = k.self_penetration_ratio;
  j["self_max_depth_mm"] = k.self_max_depth_mm;
  j["retarget_error_mm"] = k.retarget_error_mm;
  j["retarget_error_max_mm"] = k.retarget_error_max_mm;
  j["mass_kg"] = k.mass_kg;
  if (r.physics) j["physics"] = physics_json(*r.physics, i);
  return j;
}

nlohmann::ordered_json scene_json(const PlausibilityReport& r) {
  const SceneKinematicScore& s = r.kinematic.scene;
  nlohmann::ordered_json j;
  j["interperson_contact_ratio"] = s.interperson_contact_ratio;
  j["interperson_max_depth_mm"] = s.interperson_max_depth_mm;
  j["interperson_mean_depth_mm"] = s.interperson_mean_depth_mm;
  nlohmann::ordered_json pairs = nlohmann::ordered_json::array();
  for (const InterpersonPair& p : s.pairs)
    pairs.push_back({{"person_a", p.person_a},
                     {"body_a", p.body_a},
                     {"person_b", p.person_b},
                     {"body_b", p.body_b},
                     {"frames", p.frames},
                     {"max_depth_mm", 1e3 * p.max_depth_m}});
  j["interperson_pairs"] = std::move(pairs);
  if (r.physics) j["interperson_force_peak_n"] = r.physics->interperson_force_peak_n;
  return j;
}

}  // namespace

PlausibilityReport make_report(const std::string& file, KinematicScore kinematic,
                               std::optional<PhysicsResult> physics, const ReportThresholds& th) {
  PlausibilityReport r;
  r.file = file;
  r.kinematic = std::move(kinematic);
  r.physics = std::move(physics);
  for (size_t i = 0; i < r.kinematic.persons.size(); ++i) {
    const PersonKinematicScore& k = r.kinematic.persons[i];
    const int p = static_cast<int>(i);
    add_check(r, "penetration_mm", p, k.penetration_mm, th.penetration_mm);
    add_check(r, "float_mm", p, k.float_mm, th.float_mm);
    add_check(r, "skate_ratio", p, k.skate_ratio, th.skate_ratio);
    add_check(r, "jitter", p, k.jitter, th.jitter);
    r.checks.push_back({"balance_outside_ratio", p, k.balance_outside_ratio, 1.0, true, false});
    add_check(r, "self_penetration_ratio", p, k.self_penetration_ratio, th.self_penetration_ratio);
    if (k.has_reference)
      add_check(r, "retarget_error_mm", p, k.retarget_error_mm, th.retarget_error_mm);
  }
  if (r.kinematic.persons.size() > 1)
    add_check(r, "interperson_max_depth_mm", -1, r.kinematic.scene.interperson_max_depth_mm,
              th.interperson_max_depth_mm);
  if (r.physics) physics_checks(r, th);
  return r;
}

nlohmann::ordered_json report_json(const PlausibilityReport& r) {
  nlohmann::ordered_json j;
  j["file"] = r.file;
  j["num_frames"] = r.kinematic.num_frames;
  j["fps"] = r.kinematic.fps;
  nlohmann::ordered_json persons = nlohmann::ordered_json::array();
  for (size_t i = 0; i < r.kinematic.persons.size(); ++i) persons.push_back(person_json(r, i));
  j["persons"] = std::move(persons);
  j["scene"] = scene_json(r);
  nlohmann::ordered_json checks = nlohmann::ordered_json::array();
  for (const ReportCheck& c : r.checks)
    checks.push_back({{"name", c.name},
                      {"person", c.person},
                      {"value", c.value},
                      {"threshold", c.counts ? nlohmann::ordered_json(c.threshold) : nullptr},
                      {"pass", c.pass},
                      {"judged", c.counts}});
  j["checks"] = std::move(checks);
  j["verdict"] = r.plausible ? "plausible" : "implausible";
  j["failed"] = r.failed;
  return j;
}

std::string report_table(const PlausibilityReport& r) {
  std::ostringstream s;
  char line[160];
  std::snprintf(line, sizeof(line), "%-32s %-7s %12s %12s  %s\n", "check", "person", "value",
                "threshold", "result");
  s << line;
  for (const ReportCheck& c : r.checks) {
    const std::string who = c.person >= 0 ? std::to_string(c.person) : "scene";
    std::snprintf(line, sizeof(line), "%-32s %-7s %12s %12s  %s\n", c.name.c_str(), who.c_str(),
                  fmt(c.value, 4).c_str(), c.counts ? ("<= " + fmt(c.threshold, 4)).c_str() : "-",
                  !c.counts ? "info"
                  : c.pass  ? "pass"
                            : "FAIL");
    s << line;
  }
  s << "verdict: " << (r.plausible ? "plausible" : "implausible");
  if (!r.failed.empty()) {
    s << " (";
    for (size_t i = 0; i < r.failed.size(); ++i) s << (i ? "; " : "") << r.failed[i];
    s << ")";
  }
  s << "\n";
  return s.str();
}

void write_frames_csv(const PlausibilityReport& r, const std::filesystem::path& path) {
  std::ostringstream s;
  const size_t N = r.kinematic.persons.size();
  s << "frame,time_s";
  for (size_t i = 0; i < N; ++i) {
    const std::string p = numbered("p", static_cast<int64_t>(i), "_");
    s << ',' << p << "lowest_z_mm," << p << "skating," << p << "airborne," << p
      << "balance_outside," << p << "xcom_margin_mm," << p << "self_depth_mm," << p
      << "retarget_error_mm";
    if (r.physics) s << ',' << p << "residual_force_n," << p << "tracking_error_mm";
  }
  s << ",interperson_depth_mm" << (r.physics ? ",interperson_force_n" : "") << "\n";
  for (int64_t t = 0; t < r.kinematic.num_frames; ++t) {
    s << t << ',' << fmt(t / r.kinematic.fps, 8);
    for (size_t i = 0; i < N; ++i) {
      const PersonFrameScore& f = r.kinematic.persons[i].frames[t];
      s << ',' << fmt(1e3 * f.lowest_z_m, 6) << ',' << f.skating << ',' << f.airborne << ','
        << f.balance_outside << ',' << fmt(1e3 * f.xcom_margin_m, 6) << ','
        << fmt(1e3 * f.self_depth_m, 6) << ',' << fmt(1e3 * f.retarget_error_m, 6);
      if (r.physics)
        s << ',' << fmt(r.physics->persons[i].residual_force_n[t], 6) << ','
          << fmt(1e3 * r.physics->persons[i].tracking_error_m[t], 6);
    }
    s << ',' << fmt(1e3 * r.kinematic.scene.depth_m[t], 6);
    if (r.physics) s << ',' << fmt(r.physics->interperson_force_n[t], 6);
    s << "\n";
  }
  write_file_atomic(path, s.str());
}

}  // namespace umf
