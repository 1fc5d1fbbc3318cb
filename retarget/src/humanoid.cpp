// The MJCF writer: skeleton -> body tree, geometry, hinges, sites, actuators.
#include "umf/retarget/humanoid.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>
#include <vector>

#include "humanoid_template.h"
#include "umf/motion/error.h"
#include "umf/motion/metrics.h"
#include "umf/retarget/hinges.h"

namespace umf {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using retarget_detail::HumanoidTemplate;

// ---- geometry at scale 1 (the HumanML3D rest skeleton), metres --------------------------------
// Radii of the SMPL humanoid (kBodyCapsules) where it has them; the rest is this project's choice.
constexpr double kNeckRadius = 0.05;
constexpr double kClavicleRadius = 0.05;
constexpr double kHandHalf[3] = {0.04, 0.015, 0.07};  // across, thickness, along the forearm
constexpr double kHeelBack = 0.05;                    // heel behind the ankle
constexpr double kFootHalfWidth = 0.05;
constexpr double kToeLength = 0.06;  // toe box beyond the toe joint
constexpr double kToeHeight = 0.03;
constexpr double kShinSoleClearance = 0.01;  // shin capsule's end above the sole
constexpr double kComMargin = 0.05;          // rest centre of mass inside the feet by this
constexpr double kSelfContactMargin = 0.01;  // own bodies closer than this at rest: excluded

double capsule_radius(const char* name) {
  for (const BodyCapsule& c : kBodyCapsules)
    if (std::string_view(c.name) == name) return c.radius_m;
  return 0.0;  // not reached: every name below is in kBodyCapsules
}

enum class GeomType { kSphere, kCapsule, kBox };

struct GeomSpec {
  std::string name;  // without prefix
  GeomType type = GeomType::kSphere;
  Vector3d a = Vector3d::Zero();            // sphere / box centre, capsule start (body frame, m)
  Vector3d b = Vector3d::Zero();            // capsule end (body frame, m)
  double radius = 0.0;                      // sphere / capsule radius, m
  Vector3d half = Vector3d::Zero();         // box half sizes in the box frame, m
  Quaterniond q = Quaterniond::Identity();  // box frame in the body frame
  std::string part;                         // density group
  std::string material;                     // without prefix
};

// The geometry of joint j's body (body frame: origin at joint j, axes of W at rest).
// sole_z: the common sole of both feet in the rest frame (pelvis at the origin, metres).
// heel_back, toe_length: foot box behind the ankle, toe box beyond the toe joint (metres).
std::vector<GeomSpec> body_geoms(const Skeleton& sk, const std::array<Vector3d, kNumJoints>& p,
                                 double sole_z, double heel_back, double toe_length, int j,
                                 double g) {
  const auto& o = sk.offsets;
  const std::string side = std::string_view(kJointNames[j]).starts_with("left_")    ? "left_"
                           : std::string_view(kJointNames[j]).starts_with("right_") ? "right_"
                                                                                    : "";
  const bool left = side == "left_";
  auto capsule = [&](const std::string& name, int child, double r, const char* part,
                     const char* material) {
    GeomSpec s;
    s.name = name;
    s.type = GeomType::kCapsule;
    s.b = o[child];
    s.radius = r * g;
    s.part = part;
    s.material = material;
    return s;
  };
  auto sphere = [&](const std::string& name, double r, const char* part, const char* material) {
    GeomSpec s;
    s.name = name;
    s.radius = r * g;
    s.part = part;
    s.material = material;
    return s;
  };
  // foot frame: the horizontal direction ankle -> toe joint, and the sole below the ankle
  const Vector3d f = (j == kLeftAnkle || j == kRightAnkle)
                         ? o[j == kLeftAnkle ? kLeftFoot : kRightFoot]
                     : (j == kLeftFoot || j == kRightFoot) ? o[j]
                                                           : Vector3d::Zero();
  const Vector3d f_h(f.x(), f.y(), 0.0);
  const double foot_len = f_h.norm();
  const Vector3d u = foot_len > 1e-6 ? Vector3d(f_h / foot_len) : Vector3d::UnitX();
  const Quaterniond q_foot(Eigen::AngleAxisd(std::atan2(u.y(), u.x()), Vector3d::UnitZ()));
  const int ankle = left ? kLeftAnkle : kRightAnkle;
  const double sole_z_ankle = sole_z - p[ankle].z();  // the sole in the ankle frame

  switch (j) {
    case kPelvis:
      return {sphere("pelvis", capsule_radius("pelvis"), "torso", "torso"),
              capsule("lower_back", kSpine1, capsule_radius("lower_back"), "torso", "torso")};
    case kSpine1:
      return {capsule("mid_back", kSpine2, capsule_radius("mid_back"), "torso", "torso")};
    case kSpine2:
      return {capsule("chest", kSpine3, capsule_radius("chest"), "torso", "torso")};
    case kSpine3:
      return {capsule("upper_chest", kNeck, capsule_radius("upper_chest"), "torso", "torso")};
    case kNeck:
      return {capsule("neck", kHead, kNeckRadius, "head", "skin")};
    case kHead:
      return {sphere("head", capsule_radius("head"), "head", "skin")};
    case kLeftCollar:
    case kRightCollar:
      return {capsule(side + "clavicle", left ? kLeftShoulder : kRightShoulder, kClavicleRadius,
                      "torso", "torso")};
    case kLeftShoulder:
    case kRightShoulder:
      return {capsule(side + "upper_arm", left ? kLeftElbow : kRightElbow,
                      capsule_radius((side + "upper_arm").c_str()), "arms", "skin")};
    case kLeftElbow:
    case kRightElbow:
      return {capsule(side + "forearm", left ? kLeftWrist : kRightWrist,
                      capsule_radius((side + "forearm").c_str()), "arms", "skin")};
    case kLeftWrist:
    case kRightWrist: {
      // a box along the forearm direction, starting at the wrist
      GeomSpec s;
      s.name = side + "hand";
      s.type = GeomType::kBox;
      const Vector3d d = o[j].normalized();
      s.q = rotation_between(-Vector3d::UnitZ(), d);
      s.half = Vector3d(kHandHalf[0], kHandHalf[1], kHandHalf[2]) * g;
      s.a = d * s.half.z();
      s.part = "hands";
      s.material = "skin";
      return {s};
    }
    case kLeftHip:
    case kRightHip:
      return {capsule(side + "thigh", left ? kLeftKnee : kRightKnee,
                      capsule_radius((side + "thigh").c_str()), "legs", "legs")};
    case kLeftKnee:
    case kRightKnee: {
      // knee to ankle; where the ankle sits lower over the sole than the shin's radius (a flat
      // foot of the data can have it 4-5 cm up), the capsule ends higher up the bone so that
      // its round end stays kShinSoleClearance above the sole
      GeomSpec shin =
          capsule(side + "shin", ankle, capsule_radius((side + "shin").c_str()), "legs", "legs");
      const double bottom_z = p[j].z() + shin.b.z() - shin.radius;
      const double lowest_ok = sole_z + kShinSoleClearance * g;
      if (bottom_z < lowest_ok && shin.b.z() < -1e-9)
        shin.b *= std::max(0.5, 1.0 - (lowest_ok - bottom_z) / -shin.b.z());
      return {shin};
    }
    case kLeftAnkle:
    case kRightAnkle: {
      // heel to toe joint along the foot, sole to ankle height
      GeomSpec s;
      s.name = side + "foot";
      s.type = GeomType::kBox;
      s.q = q_foot;
      const double back = heel_back;
      s.half = Vector3d((foot_len + back) / 2.0, kFootHalfWidth * g, -sole_z_ankle / 2.0);
      s.a = u * ((foot_len - back) / 2.0) + Vector3d(0, 0, sole_z_ankle / 2.0);
      s.part = "feet";
      s.material = "feet";
      return {s};
    }
    case kLeftFoot:
    case kRightFoot: {
      // toe joint forward, on the same sole as the foot box
      GeomSpec s;
      s.name = side + "toes";
      s.type = GeomType::kBox;
      s.q = q_foot;
      const double sole_z_toe = sole_z - p[j].z();  // the sole in the toe frame
      s.half = Vector3d(toe_length / 2.0, kFootHalfWidth * g, kToeHeight * g / 2.0);
      s.a = u * s.half.x() + Vector3d(0, 0, sole_z_toe + s.half.z());
      s.part = "feet";
      s.material = "feet";
      return {s};
    }
    default:
      return {};
  }
}

// Lowest z of a geom whose body origin is at p (body axes = W).
double geom_lowest_z(const GeomSpec& s, const Vector3d& p) {
  switch (s.type) {
    case GeomType::kSphere:
      return p.z() + s.a.z() - s.radius;
    case GeomType::kCapsule:
      return p.z() + std::min(s.a.z(), s.b.z()) - s.radius;
    case GeomType::kBox: {
      const Eigen::Matrix3d R = s.q.toRotationMatrix();
      double extent = 0.0;
      for (int k = 0; k < 3; ++k) extent += std::abs(R(2, k)) * s.half[k];
      return p.z() + s.a.z() - extent;
    }
  }
  return 0.0;
}

// A capsule (segment + radius) enclosing a geom, in W at rest (for self-contact filtering).
struct Hull {
  Vector3d a, b;
  double r;
};
Hull geom_hull(const GeomSpec& s, const Vector3d& p) {
  if (s.type == GeomType::kSphere) return {p + s.a, p + s.a, s.radius};
  if (s.type == GeomType::kCapsule) return {p + s.a, p + s.b, s.radius};
  int k = 0;
  s.half.maxCoeff(&k);
  Vector3d others = s.half;
  others[k] = 0.0;
  const Vector3d axis = s.q * (Vector3d::Unit(k) * s.half[k]);
  return {p + s.a - axis, p + s.a + axis, others.norm()};
}

// The shortest text that reads back as the same double (MuJoCo parses it exactly).
std::string num(double v) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, std::abs(v) < 1e-15 ? 0.0 : v);
  return std::string(buffer, result.ptr);
}
std::string vec(const Vector3d& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }

const char* joint_group(int j) {
  switch (j) {
    case kSpine1:
    case kSpine2:
    case kSpine3:
      return "spine";
    case kNeck:
      return "neck";
    case kHead:
      return "head";
    case kLeftCollar:
    case kRightCollar:
      return "collar";
    case kLeftShoulder:
    case kRightShoulder:
      return "shoulder";
    case kLeftElbow:
    case kRightElbow:
      return "elbow";
    case kLeftWrist:
    case kRightWrist:
      return "wrist";
    case kLeftHip:
    case kRightHip:
      return "hip";
    case kLeftKnee:
    case kRightKnee:
      return "knee";
    case kLeftAnkle:
    case kRightAnkle:
      return "ankle";
    default:
      return "toe";
  }
}

void check_skeleton(const Skeleton& sk) {
  for (int j = 0; j < kNumJoints; ++j) {
    if (!sk.offsets[j].allFinite())
      fail("humanoid",
           std::string("skeleton offset of ") + std::string(kJointNames[j]) + " is not finite");
    if (j == kPelvis) continue;
    const double len = sk.offsets[j].norm();
    if (len < kMinBone_m)
      fail("humanoid", "bone " + std::string(kJointNames[kParents[j]]) + " -> " +
                           std::string(kJointNames[j]) + " has length " + num(len) +
                           " m (at least " + num(kMinBone_m) + " m)");
  }
}

void check_prefix(const std::string& prefix) {
  if (prefix.size() > 32) fail("humanoid", "prefix '" + prefix + "' is longer than 32 characters");
  for (char c : prefix)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_'))
      fail("humanoid", "prefix '" + prefix + "' may only hold letters, digits and '_'");
}

// Joint-only size: neck above the lowest foot joint at rest plus the head bone (metres).
double skeleton_size(const Skeleton& sk) {
  Pose rest;
  for (auto& q : rest.q_local) q.setIdentity();
  const auto p = fk_frame(sk, rest);
  double low = p[kLeftAnkle].z();
  for (int j : {kLeftAnkle, kRightAnkle, kLeftFoot, kRightFoot}) low = std::min(low, p[j].z());
  return p[kNeck].z() - low + sk.offsets[kHead].norm();
}

struct Layout {
  std::array<Vector3d, kNumJoints> p_rest;  // rest positions, pelvis at the origin
  std::array<std::vector<GeomSpec>, kNumJoints> geoms;
  double pelvis_height = 0.0;
  double stature = 0.0;
};

// Centre of mass of the rest pose (pelvis at the origin) from the geoms' volumes and densities.
Vector3d rest_com(const Layout& l, const std::map<std::string, double>& density) {
  constexpr double pi = 3.14159265358979323846;
  Vector3d sum = Vector3d::Zero();
  double mass = 0.0;
  for (int j = 0; j < kNumJoints; ++j) {
    for (const GeomSpec& s : l.geoms[j]) {
      double volume = 0.0;
      Vector3d c = l.p_rest[j] + s.a;
      if (s.type == GeomType::kSphere) {
        volume = 4.0 / 3.0 * pi * std::pow(s.radius, 3);
      } else if (s.type == GeomType::kCapsule) {
        volume =
            pi * s.radius * s.radius * (s.b - s.a).norm() + 4.0 / 3.0 * pi * std::pow(s.radius, 3);
        c = l.p_rest[j] + (s.a + s.b) / 2.0;
      } else {
        volume = 8.0 * s.half.prod();
      }
      const double m = volume * density.at(s.part);
      sum += m * c;
      mass += m;
    }
  }
  return sum / mass;
}

// toe_height_m: the common sole below the lower toe joint (metres; FootShape).
Layout layout(const Skeleton& sk, double g, double toe_height_m,
              const std::map<std::string, double>& density) {
  Layout l;
  Pose rest;
  for (auto& q : rest.q_local) q.setIdentity();
  l.p_rest = fk_frame(sk, rest);
  // one sole plane for both feet, below the lowest foot joint
  double sole_z = l.p_rest[kLeftAnkle].z();
  for (int j : {kLeftAnkle, kRightAnkle, kLeftFoot, kRightFoot})
    sole_z = std::min(sole_z, l.p_rest[j].z());
  sole_z -= toe_height_m;
  double heel_back = kHeelBack * g, toe_length = kToeLength * g;
  for (int j = 0; j < kNumJoints; ++j)
    l.geoms[j] = body_geoms(sk, l.p_rest, sole_z, heel_back, toe_length, j, g);
  // feet long enough that the rest centre of mass lies over them with a margin (a skeleton
  // whose hips sit forward of the trunk would otherwise tip over backwards)
  const Vector3d com = rest_com(l, density);
  for (int ankle : {kLeftAnkle, kRightAnkle}) {
    const int toe = ankle == kLeftAnkle ? kLeftFoot : kRightFoot;
    const Vector3d f = sk.offsets[toe];
    const Vector3d f_h(f.x(), f.y(), 0.0);
    const Vector3d u = f_h.norm() > 1e-6 ? Vector3d(f_h.normalized()) : Vector3d::UnitX();
    heel_back = std::max(heel_back, (l.p_rest[ankle] - com).dot(u) + kComMargin * g);
    toe_length = std::max(toe_length, (com - l.p_rest[toe]).dot(u) + kComMargin * g);
  }
  double lowest = 0.0;
  for (int j = 0; j < kNumJoints; ++j) {
    l.geoms[j] = body_geoms(sk, l.p_rest, sole_z, heel_back, toe_length, j, g);
    for (const GeomSpec& s : l.geoms[j]) lowest = std::min(lowest, geom_lowest_z(s, l.p_rest[j]));
  }
  l.pelvis_height = -lowest;
  l.stature =
      l.pelvis_height + l.p_rest[kNeck].z() + sk.offsets[kHead].norm() + capsule_radius("head") * g;
  return l;
}

std::string body_xml(const Layout& l, const Skeleton& sk, const HumanoidTemplate& t,
                     const std::string& P, int j, int depth) {
  const std::string pad(2 * depth, ' ');
  std::ostringstream x;
  const Vector3d pos = j == kPelvis ? Vector3d(0, 0, l.pelvis_height) : sk.offsets[j];
  x << pad << "<body name=\"" << P << kJointNames[j] << "\" pos=\"" << vec(pos) << "\"";
  if (j == kPelvis) x << " childclass=\"" << P << "humanoid\"";
  x << ">\n";
  if (j == kPelvis) {
    x << pad << "  <freejoint name=\"" << P << "root\"/>\n";
  } else {
    const auto& gains = t.gains.at(joint_group(j));
    for (const Hinge& h : humanoid_hinges()) {
      if (h.joint != j) continue;
      x << pad << "  <joint name=\"" << hinge_name(h, P)
        << "\" type=\"hinge\" pos=\"0 0 0\" axis=\"" << vec(Vector3d::Unit(h.axis))
        << "\" limited=\"true\" range=\"" << num(h.lo_rad) << " " << num(h.hi_rad)
        << "\" damping=\"" << num(gains.kd) << "\" armature=\"" << num(gains.armature) << "\"/>\n";
    }
  }
  for (const GeomSpec& s : l.geoms[j]) {
    x << pad << "  <geom name=\"" << P << s.name << "\" ";
    if (s.type == GeomType::kSphere)
      x << "type=\"sphere\" pos=\"" << vec(s.a) << "\" size=\"" << num(s.radius) << "\"";
    else if (s.type == GeomType::kCapsule)
      x << "type=\"capsule\" fromto=\"" << vec(s.a) << " " << vec(s.b) << "\" size=\""
        << num(s.radius) << "\"";
    else
      x << "type=\"box\" pos=\"" << vec(s.a) << "\" quat=\"" << num(s.q.w()) << " " << num(s.q.x())
        << " " << num(s.q.y()) << " " << num(s.q.z()) << "\" size=\"" << vec(s.half) << "\"";
    x << " density=\"" << num(t.density.at(s.part)) << "\" material=\"" << P << s.material
      << "\"/>\n";
  }
  x << pad << "  <site name=\"" << P << kJointNames[j] << "\" pos=\"0 0 0\"/>\n";
  for (int c = j + 1; c < kNumJoints; ++c)
    if (kParents[c] == j) x << body_xml(l, sk, t, P, c, depth + 1);
  x << pad << "</body>\n";
  return x.str();
}

std::string contact_xml(const Layout& l, const std::string& P, double g) {
  std::ostringstream x;
  for (int a = 0; a < kNumJoints; ++a) {
    for (int b = a + 1; b < kNumJoints; ++b) {
      if (kParents[b] == a) continue;  // MuJoCo filters parent-child contacts itself
      double clearance = 1e9;
      for (const GeomSpec& ga : l.geoms[a])
        for (const GeomSpec& gb : l.geoms[b]) {
          const Hull ha = geom_hull(ga, l.p_rest[a]), hb = geom_hull(gb, l.p_rest[b]);
          clearance =
              std::min(clearance, segment_segment_distance(ha.a, ha.b, hb.a, hb.b) - ha.r - hb.r);
        }
      if (clearance < kSelfContactMargin * g)
        x << "  <exclude body1=\"" << P << kJointNames[a] << "\" body2=\"" << P << kJointNames[b]
          << "\"/>\n";
    }
  }
  return x.str();
}

std::string actuator_xml(const HumanoidTemplate& t, const std::string& P) {
  std::ostringstream x;
  for (const Hinge& h : humanoid_hinges()) {
    const auto& gains = t.gains.at(joint_group(h.joint));
    const std::string name = hinge_name(h, P);
    x << "  <position name=\"" << name << "\" joint=\"" << name << "\" class=\"" << P
      << "humanoid\" kp=\"" << num(gains.kp) << "\" ctrlrange=\"" << num(h.lo_rad) << " "
      << num(h.hi_rad) << "\" forcerange=\"" << num(-gains.force_nm) << " " << num(gains.force_nm)
      << "\"/>\n";
  }
  return x.str();
}

std::string indent(const std::string& text, int spaces) {
  const std::string pad(spaces, ' ');
  std::string out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out += line.empty() ? "\n" : pad + line + "\n";
  return out;
}

// Turns each ankle -> toe joint bone down by `pitch` rad below horizontal (keeping its length and
// heading), the slope a flat foot of the data has (FootShape).
void pitch_feet(Skeleton& sk, double pitch) {
  for (int toe : {kLeftFoot, kRightFoot}) {
    const Vector3d f = sk.offsets[toe];
    const Vector3d f_h(f.x(), f.y(), 0.0);
    const Vector3d u = f_h.norm() > 1e-9 ? Vector3d(f_h.normalized()) : Vector3d::UnitX();
    sk.offsets[toe] = f.norm() * (std::cos(pitch) * u - std::sin(pitch) * Vector3d::UnitZ());
  }
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

FootShape estimate_foot_shape(const Motion& motion) {
  FootShape shape;
  const int64_t T = motion.num_frames();
  if (T < 2) return shape;
  std::vector<double> pitches, toe_heights;
  for (const auto& [ankle, toe] :
       {std::pair{kLeftAnkle, kLeftFoot}, std::pair{kRightAnkle, kRightFoot}}) {
    double toe_lowest = std::numeric_limits<double>::infinity(), ankle_lowest = toe_lowest;
    for (int64_t t = 0; t < T; ++t) {
      toe_lowest = std::min(toe_lowest, motion.joint_d(t, toe).z());
      ankle_lowest = std::min(ankle_lowest, motion.joint_d(t, ankle).z());
    }
    for (int64_t t = 0; t < T; ++t) {
      const Vector3d p_toe = motion.joint_d(t, toe);
      const int64_t a = std::max<int64_t>(t - 1, 0), b = std::min<int64_t>(t + 1, T - 1);
      Vector3d v = (motion.joint_d(b, toe) - motion.joint_d(a, toe)) * (motion.fps / (b - a));
      v.z() = 0.0;
      // flat: toe and ankle both near their lowest (heel strike lifts the toe, push-off the heel)
      if (p_toe.z() > toe_lowest + 0.01 || motion.joint_d(t, ankle).z() > ankle_lowest + 0.01 ||
          v.norm() > 0.3)
        continue;
      const Vector3d bone = p_toe - motion.joint_d(t, ankle);
      if (bone.norm() < kMinBone_m) continue;
      pitches.push_back(std::asin(std::clamp(-bone.z() / bone.norm(), -1.0, 1.0)));
      toe_heights.push_back(p_toe.z());
    }
  }
  if (pitches.empty()) return shape;
  shape.planted_frames = static_cast<int64_t>(pitches.size());
  shape.foot_pitch_rad = std::clamp(median(pitches), 0.0, 0.8);
  shape.toe_height_m = std::clamp(median(toe_heights), 0.0, 0.04);
  return shape;
}

Humanoid humanoid_build(const Skeleton& skeleton, const HumanoidOptions& options,
                        const std::filesystem::path& template_dir) {
  check_skeleton(skeleton);
  check_prefix(options.prefix);
  if (options.height_m != 0.0 &&
      !(std::isfinite(options.height_m) && options.height_m >= kMinHeight_m &&
        options.height_m <= kMaxHeight_m))
    fail("humanoid", "height " + num(options.height_m) + " m outside [" + num(kMinHeight_m) + ", " +
                         num(kMaxHeight_m) + "] m");
  const HumanoidTemplate t = retarget_detail::template_read(template_dir);

  // geometry scale from the skeleton's size; then scale everything to the stature asked for
  static const double reference_size = skeleton_size(humanml3d_skeleton(true, 1.0));
  Humanoid h;
  h.skeleton = skeleton;
  h.skeleton.offsets[kPelvis].setZero();
  h.scale = skeleton_size(h.skeleton) / reference_size;
  if (!(h.scale > 0.0))
    fail("humanoid", "skeleton has no height (neck not above the feet at rest)");
  const double pitch = options.foot_pitch_rad.value_or(kDefaultFootPitch_rad);
  double toe_height = options.toe_height_m.value_or(kDefaultToeHeight_m * h.scale);
  if (!std::isfinite(pitch) || pitch < -0.8 || pitch > 0.8)
    fail("humanoid", "foot pitch " + num(pitch) + " rad outside [-0.8, 0.8]");
  if (options.toe_height_m && !(toe_height >= 0.0 && toe_height <= 0.1))
    fail("humanoid", "toe height " + num(toe_height) + " m outside [0, 0.1]");
  pitch_feet(h.skeleton, pitch);
  Layout l = layout(h.skeleton, h.scale, toe_height, t.density);
  if (options.height_m > 0.0) {
    const double k = options.height_m / l.stature;
    for (auto& o : h.skeleton.offsets) o *= k;
    h.scale *= k;
    toe_height *= k;
    l = layout(h.skeleton, h.scale, toe_height, t.density);
  } else if (!(l.stature >= kMinHeight_m && l.stature <= kMaxHeight_m)) {
    fail("humanoid", "skeleton stature " + num(l.stature) + " m outside [" + num(kMinHeight_m) +
                         ", " + num(kMaxHeight_m) + "] m (give a height to scale it)");
  }
  h.stature_m = l.stature;
  h.pelvis_height_m = l.pelvis_height;
  for (int j = 0; j < kNumJoints; ++j)
    h.p_rest_W[j] = l.p_rest[j] + Vector3d(0, 0, l.pelvis_height);

  const std::string& P = options.prefix;
  h.parts.defaults = retarget_detail::with_prefix(t.defaults_xml, P);
  h.parts.assets = retarget_detail::with_prefix(t.assets_xml, P);
  h.parts.body = body_xml(l, h.skeleton, t, P, kPelvis, 0);
  h.parts.contact = contact_xml(l, P, h.scale);
  h.parts.actuators = actuator_xml(t, P);

  std::ostringstream x;
  x << "<!-- umf humanoid (retarget/README.md): stature " << num(h.stature_m)
    << " m, Z-up, metres, radians -->\n";
  x << "<mujoco model=\"" << options.model_name << "\">\n";
  x << "  <compiler angle=\"radian\" inertiafromgeom=\"true\"/>\n";
  x << "  <default>\n" << indent(h.parts.defaults, 4) << "  </default>\n";
  x << "  <asset>\n" << indent(h.parts.assets, 4);
  if (options.floor)
    x << "    <texture name=\"floor_grid\" type=\"2d\" builtin=\"checker\" rgb1=\"0.2 0.3 0.4\" "
         "rgb2=\"0.1 0.15 0.2\" width=\"512\" height=\"512\"/>\n"
         "    <material name=\"floor_grid\" texture=\"floor_grid\" texrepeat=\"10 10\" "
         "reflectance=\"0.1\"/>\n";
  x << "  </asset>\n";
  x << "  <worldbody>\n";
  if (options.floor)
    x << "    <light name=\"light\" pos=\"0 0 5\" dir=\"0 0 -1\" directional=\"true\"/>\n"
         "    <geom name=\"floor\" type=\"plane\" size=\"20 20 0.1\" material=\"floor_grid\"/>\n";
  x << indent(h.parts.body, 4) << "  </worldbody>\n";
  if (!h.parts.contact.empty())
    x << "  <contact>\n" << indent(h.parts.contact, 2) << "  </contact>\n";
  x << "  <actuator>\n" << indent(h.parts.actuators, 2) << "  </actuator>\n";
  x << "</mujoco>\n";
  h.mjcf = x.str();
  return h;
}

std::string humanoid_mjcf(const Skeleton& skeleton, const HumanoidOptions& options,
                          const std::filesystem::path& template_dir) {
  return humanoid_build(skeleton, options, template_dir).mjcf;
}

}  // namespace umf
