// The humanoid's template folder (models/humanoid): humanoid.json (gains, densities),
// defaults.xml and assets.xml (MJCF fragments with "{prefix}" placeholders).
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <string>

namespace umf::retarget_detail {

struct JointGains {
  double kp = 0.0;        // position actuator gain, N m / rad
  double kd = 0.0;        // joint damping, N m s / rad
  double armature = 0.0;  // kg m^2
  double force_nm = 0.0;  // actuator torque limit, N m
};

struct HumanoidTemplate {
  std::map<std::string, JointGains> gains;     // by joint group (spine, neck, head, ...)
  std::map<std::string, double> density;       // kg / m^3 by body part (torso, head, arms, ...)
  std::string defaults_xml;                    // with "{prefix}" placeholders
  std::string assets_xml;
};

// Joint groups and body parts the template must define.
inline constexpr std::array<const char*, 11> kJointGroups = {
    "spine", "neck", "head", "collar", "shoulder", "elbow", "wrist", "hip", "knee", "ankle", "toe"};
inline constexpr std::array<const char*, 6> kBodyParts = {"torso", "head", "arms",
                                                          "hands", "legs", "feet"};

// Reads and checks the three files; throws Error("<file>: <what>") when one is missing or bad.
HumanoidTemplate template_read(const std::filesystem::path& dir);

// Replaces every "{prefix}" in text.
std::string with_prefix(const std::string& text, const std::string& prefix);

}  // namespace umf::retarget_detail
