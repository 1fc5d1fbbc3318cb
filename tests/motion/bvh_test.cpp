// Tests for bvh_parse.cpp (BvhTest), bvh_import.cpp (BvhImportTest) and bvh_export.cpp
// (BvhExportTest): parser and forward kinematics on tiny inline files and on the real CMU and
// Boxing_Toes clips of Debian's assimp-testmodels, every parser error, import plausibility, and
// export/import round trips.
#include "umf/motion/bvh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "fixtures.h"
#include "test_paths.h"
#include "umf/motion/error.h"
#include "umf/motion/kinematics.h"
#include "umf/motion/npy.h"

namespace umf {
namespace {

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

const std::filesystem::path kCmu03Bvh = "/usr/share/assimp/models/BVH/01_03.bvh";
const std::filesystem::path kBoxingBvh = "/usr/share/assimp/models/BVH/Boxing_Toes.bvh";

#define UMF_REQUIRE_FILE(path)                                                        \
  do {                                                                                \
    if (!std::filesystem::exists(path))                                               \
      GTEST_SKIP() << (path) << " not found (Debian package assimp-testmodels)";      \
  } while (0)

double deg(double d) { return d * std::numbers::pi / 180.0; }

// A root with one joint and an end site; the root's rotation channels are `rotations` (listed
// order) with the given values, so the end site shows the composed rotation.
std::string two_bone_bvh(const std::string& rotations, const std::string& values) {
  return "HIERARCHY\n"
         "ROOT root\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition " +
         rotations +
         "\n"
         "  JOINT child\n  {\n    OFFSET 1 0 0\n    CHANNELS 0\n"
         "    End Site\n    {\n      OFFSET 0 2 0\n    }\n  }\n}\n"
         "MOTION\nFrames: 1\nFrame Time: 0.1\n"
         "0 0 0 " + values + "\n";
}

// A minimal well-formed file; the error cases below each break one thing in it.
const char* kTinyBvh =
    "HIERARCHY\n"                       // line 1
    "ROOT Hips\n"                       // 2
    "{\n"                               // 3
    "  OFFSET 0 0 0\n"                  // 4
    "  CHANNELS 3 Xposition Yposition Zposition\n"  // 5
    "  End Site\n"                      // 6
    "  {\n"                             // 7
    "    OFFSET 0 1 0\n"                // 8
    "  }\n"                             // 9
    "}\n"                               // 10
    "MOTION\n"                          // 11
    "Frames: 2\n"                       // 12
    "Frame Time: 0.5\n"                 // 13
    "1 2 3\n"                           // 14
    "4 5 6\n";                          // 15

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// The message of the Error that bvh_read throws for `text` stored as dir / file_name.
std::string read_error(const std::filesystem::path& dir, const std::string& file_name,
                       const std::string& text) {
  const auto path = dir / file_name;
  std::ofstream(path, std::ios::binary) << text;
  try {
    bvh_read(path);
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << file_name << ": bvh_read accepted the input";
  return "";
}

// ---- BvhTest: parser and forward kinematics ----

TEST(BvhTest, ParsesTinyFile) {
  const BvhClip clip = bvh_parse(kTinyBvh, "tiny.bvh");
  ASSERT_EQ(clip.joints.size(), 2u);
  EXPECT_EQ(clip.joints[0].name, "Hips");
  EXPECT_EQ(clip.joints[1].name, "Hips/End");
  EXPECT_TRUE(clip.joints[1].end_site);
  EXPECT_EQ(clip.joints[1].parent, 0);
  EXPECT_EQ(clip.num_channels, 3);
  EXPECT_EQ(clip.num_frames, 2);
  EXPECT_DOUBLE_EQ(clip.frame_time_s, 0.5);
  EXPECT_EQ(clip.values, (std::vector<double>{1, 2, 3, 4, 5, 6}));
  // root positions add to the root offset; the end site follows
  const auto p = bvh_fk_frame(clip, 1);
  EXPECT_TRUE(p[0].isApprox(Vector3d(4, 5, 6)));
  EXPECT_TRUE(p[1].isApprox(Vector3d(4, 6, 6)));
}

TEST(BvhTest, ToleratesCrlfTabsAndBlankLines) {
  std::string messy;
  for (char c : std::string(kTinyBvh)) {
    if (c == '\n') messy += " \t\r\n\r\n";
    else if (c == ' ') messy += " \t ";
    else messy += c;
  }
  const BvhClip a = bvh_parse(kTinyBvh, "tiny.bvh");
  const BvhClip b = bvh_parse("\xEF\xBB\xBF" + messy, "messy.bvh");  // with a byte order mark
  EXPECT_EQ(b.joints.size(), a.joints.size());
  EXPECT_EQ(b.joints[0].name, "Hips");
  EXPECT_EQ(b.values, a.values);
  EXPECT_DOUBLE_EQ(b.frame_time_s, a.frame_time_s);
}

// Hand-computed: the end site is child + (0, 2, 0) in the child's frame, the child is root +
// (1, 0, 0), and the root's rotation applies to both.
TEST(BvhTest, RotationChannelsComposeInListedOrder) {
  // X = 90 then Y = 90: R = Rx(90) Ry(90). Ry(90) (1,0,0) = (0,0,-1), Rx(90) (0,0,-1) = (0,1,0);
  // Ry(90) (0,2,0) = (0,2,0), Rx(90) (0,2,0) = (0,0,2).
  {
    const auto p = bvh_fk_frame(bvh_parse(two_bone_bvh("Xrotation Yrotation Zrotation", "90 90 0"), "xyz"), 0);
    EXPECT_LT((p[1] - Vector3d(0, 1, 0)).norm(), 1e-12);
    EXPECT_LT((p[2] - Vector3d(0, 1, 2)).norm(), 1e-12);
  }
  // the same angles listed Y first: R = Ry(90) Rx(90). Rx(90) (1,0,0) = (1,0,0) -> (0,0,-1);
  // Rx(90) (0,2,0) = (0,0,2) -> Ry(90) (0,0,2) = (2,0,0).
  {
    const auto p = bvh_fk_frame(bvh_parse(two_bone_bvh("Yrotation Xrotation Zrotation", "90 90 0"), "yxz"), 0);
    EXPECT_LT((p[1] - Vector3d(0, 0, -1)).norm(), 1e-12);
    EXPECT_LT((p[2] - Vector3d(2, 0, -1)).norm(), 1e-12);
  }
  // ZXY (Boxing_Toes' order) with Z = 90, X = 90: R = Rz(90) Rx(90). Rx (1,0,0) = (1,0,0),
  // Rz(90) (1,0,0) = (0,1,0); Rx (0,2,0) = (0,0,2), Rz (0,0,2) = (0,0,2).
  {
    const auto p = bvh_fk_frame(bvh_parse(two_bone_bvh("Zrotation Xrotation Yrotation", "90 90 0"), "zxy"), 0);
    EXPECT_LT((p[1] - Vector3d(0, 1, 0)).norm(), 1e-12);
    EXPECT_LT((p[2] - Vector3d(0, 1, 2)).norm(), 1e-12);
  }
}

TEST(BvhTest, EveryRotationOrderMatchesTheProductOfItsChannels) {
  const std::array<std::string, 3> names = {"Xrotation", "Yrotation", "Zrotation"};
  const std::array<double, 3> angles_deg = {30, 50, 70};  // about X, Y, Z
  std::array<int, 3> order = {0, 1, 2};
  do {
    std::string channels, values;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    for (int axis : order) {
      channels += names[axis] + " ";
      values += std::to_string(angles_deg[axis]) + " ";
      R = R * AngleAxisd(deg(angles_deg[axis]), Vector3d::Unit(axis)).toRotationMatrix();
    }
    const auto p = bvh_fk_frame(bvh_parse(two_bone_bvh(channels, values), channels), 0);
    EXPECT_LT((p[1] - R * Vector3d(1, 0, 0)).norm(), 1e-12) << channels;
    EXPECT_LT((p[2] - R * Vector3d(1, 2, 0)).norm(), 1e-12) << channels;
  } while (std::next_permutation(order.begin(), order.end()));
}

TEST(BvhTest, ChannelSubsetsAndChildRotations) {
  // root: only Zposition and Yrotation; child rotates its end site by Z = 90
  const std::string text =
      "HIERARCHY\nROOT r\n{\n OFFSET 1 0 0\n CHANNELS 2 Zposition Yrotation\n"
      " JOINT c\n {\n  OFFSET 0 0 1\n  CHANNELS 1 Zrotation\n"
      "  End Site\n  {\n   OFFSET 1 0 0\n  }\n }\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.1\n5 90 90\n";
  const BvhClip clip = bvh_parse(text, "subset");
  EXPECT_EQ(clip.num_channels, 3);
  const auto p = bvh_fk_frame(clip, 0);
  // root at (1, 0, 5); Ry(90) maps (0,0,1) to (1,0,0): child at (2, 0, 5);
  // end: Ry(90) Rz(90) (1,0,0) = Ry(90) (0,1,0) = (0,1,0)
  EXPECT_LT((p[0] - Vector3d(1, 0, 5)).norm(), 1e-12);
  EXPECT_LT((p[1] - Vector3d(2, 0, 5)).norm(), 1e-12);
  EXPECT_LT((p[2] - Vector3d(2, 1, 5)).norm(), 1e-12);
}

TEST(BvhTest, ParsesCmuClip) {
  UMF_REQUIRE_FILE(test::kCmuBvh);
  const BvhClip clip = bvh_read(test::kCmuBvh);
  int joints = 0;
  for (const BvhJoint& j : clip.joints) joints += j.end_site ? 0 : 1;
  EXPECT_EQ(joints, 31);
  EXPECT_EQ(clip.joints.size(), 38u);  // 31 joints + 7 end sites
  EXPECT_EQ(clip.num_channels, 96);
  EXPECT_EQ(clip.num_frames, 2752);
  EXPECT_DOUBLE_EQ(bvh_frame_rate_hz(clip), 120.0);  // ".0083333" snapped
  ASSERT_TRUE(bvh_find_joint(clip, "LeftToeBase"));
  EXPECT_TRUE(bvh_find_joint(clip, "Head/End"));
  EXPECT_FALSE(bvh_find_joint(clip, "Tail"));
}

TEST(BvhTest, ParsesBoxingToesWithItsExtraFrameLine) {
  UMF_REQUIRE_FILE(kBoxingBvh);
  const BvhClip clip = bvh_read(kBoxingBvh);
  EXPECT_EQ(clip.joints.size(), 26u);  // 21 joints + 5 end sites
  EXPECT_EQ(clip.num_channels, 66);
  EXPECT_EQ(clip.num_frames, 3069);  // as declared; the file holds one line more
  EXPECT_DOUBLE_EQ(bvh_frame_rate_hz(clip), 100.0);
}

struct BadCase {
  std::string label;   // file name stem
  std::string text;    // the malformed file
  std::string phrase;  // what the message must say
};

std::vector<BadCase> bad_cases() {
  const std::string t = kTinyBvh;
  return {
      {"empty", "", "empty file"},
      {"blank", " \r\n\t\n", "empty file"},
      {"no_hierarchy", replaced(t, "HIERARCHY\n", ""), "line 1: missing HIERARCHY"},
      {"no_root", "HIERARCHY\nMOTION\nFrames: 1\n", "line 2: missing ROOT"},
      {"no_motion", t.substr(0, t.find("MOTION")), "missing MOTION"},
      {"motion_misspelt", replaced(t, "MOTION", "MOTIONS"), "line 11: missing MOTION"},
      {"unclosed_brace", replaced(t, "}\nMOTION", "MOTION"), "unbalanced braces"},
      {"extra_brace", replaced(t, "}\nMOTION", "}\n}\nMOTION"), "line 11: unbalanced braces"},
      {"unclosed_end_site", replaced(t, "    OFFSET 0 1 0\n  }\n", "    OFFSET 0 1 0\n"),
       "unbalanced braces"},
      {"end_site_channels", replaced(t, "OFFSET 0 1 0\n", "OFFSET 0 1 0\n CHANNELS 1 Xrotation\n"),
       "line 9: unexpected 'CHANNELS' in the End Site of line 6"},
      {"bad_offset", replaced(t, "OFFSET 0 0 0", "OFFSET 0 zero 0"), "line 4: bad number 'zero'"},
      {"bad_value", replaced(t, "4 5 6", "4 5.5.5 6"), "line 15: bad number '5.5.5'"},
      {"unknown_channel", replaced(t, "Yposition", "Yrot"), "line 5: unknown channel name 'Yrot'"},
      {"short_frame", replaced(t, "4 5 6", "4 5"),
       "line 15: channel count mismatch in frame 1: expected 3 values, got 2"},
      {"long_frame", replaced(t, "1 2 3", "1 2 3 4"),
       "line 14: channel count mismatch in frame 0: expected 3 values, got 4"},
      {"truncated", replaced(t, "Frames: 2", "Frames: 3"), "truncated motion"},
      {"zero_frames", replaced(t, "Frames: 2", "Frames: 0"), "line 12: zero frames"},
      {"zero_frame_time", replaced(t, "Frame Time: 0.5", "Frame Time: 0"), "line 13: Frame Time"},
      {"negative_frame_time", replaced(t, "Frame Time: 0.5", "Frame Time: -0.01"), "Frame Time"},
      {"absurd_frame_time", replaced(t, "Frame Time: 0.5", "Frame Time: 1e6"), "Frame Time"},
      {"nan_value", replaced(t, "4 5 6", "4 nan 6"), "line 15: non-finite value 'nan'"},
      {"inf_offset", replaced(t, "OFFSET 0 1 0", "OFFSET 0 inf 0"), "line 8: non-finite value"},
      {"duplicate_name",
       replaced(t, "  End Site\n", "  JOINT Hips\n  {\n    OFFSET 0 0 0\n  }\n  End Site\n"),
       "line 6: duplicate joint name 'Hips' (first on line 2)"},
      {"too_many_frames", replaced(t, "Frames: 2", "Frames: 1000001"), "too many frames"},
  };
}

TEST(BvhTest, EveryMalformedFileIsAnErrorNamingFileAndProblem) {
  const auto dir = test::scratch_dir();
  for (const BadCase& c : bad_cases()) {
    const std::string message = read_error(dir, c.label + ".bvh", c.text);
    EXPECT_NE(message.find(c.label + ".bvh: "), std::string::npos) << message;
    EXPECT_NE(message.find(c.phrase), std::string::npos) << c.label << ": " << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;  // one line
  }
}

TEST(BvhTest, TooManyJointsIsAnError) {
  std::string text = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n";
  for (int j = 0; j < kMaxBvhJoints; ++j)
    text += "JOINT j" + std::to_string(j) + "\n{\nOFFSET 0 1 0\n}\n";
  text += "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0\n";
  const std::string message = read_error(test::scratch_dir(), "many.bvh", text);
  EXPECT_NE(message.find("many.bvh: line "), std::string::npos) << message;
  EXPECT_NE(message.find("too many joints"), std::string::npos) << message;
}

TEST(BvhTest, MissingFileIsAnError) {
  EXPECT_THROW(bvh_read(test::scratch_dir() / "absent.bvh"), Error);
}

// ---- BvhImportTest: SMPL-22 maps, resampling, frames, grounding ----

BvhImportOptions import_options(double fps, bool ground = true,
                                std::optional<double> scale_m_per_unit = std::nullopt) {
  BvhImportOptions options;
  options.fps = fps;
  options.ground = ground;
  options.scale_m_per_unit = scale_m_per_unit;
  return options;
}

// Per-frame summaries of an imported motion, for plausibility checks.
struct MotionStats {
  double median_head_height_m = 0;  // head above the lowest foot joint of the frame
  double min_lowest_foot_m = 0;     // over frames: height of the lowest foot joint
  double frac_foot_near_ground = 0; // frames whose lowest foot joint is below 5 cm
  double frac_upright = 0;          // head above pelvis above both knees
  double frac_left_on_left = 0;     // (forward x across) . up > 0, forward from the feet
};

MotionStats motion_stats(const Motion& m) {
  MotionStats s;
  std::vector<double> head_heights;
  int near = 0, upright = 0, left = 0;
  s.min_lowest_foot_m = 1e9;
  for (int64_t t = 0; t < m.num_frames(); ++t) {
    double lowest = 1e9;
    for (int j : {kLeftAnkle, kRightAnkle, kLeftFoot, kRightFoot}) lowest = std::min(lowest, m.joint_d(t, j).z());
    head_heights.push_back(m.joint_d(t, kHead).z() - lowest);
    s.min_lowest_foot_m = std::min(s.min_lowest_foot_m, lowest);
    near += lowest < 0.05;
    const double pelvis_z = m.joint_d(t, kPelvis).z();
    upright += m.joint_d(t, kHead).z() > pelvis_z && pelvis_z > m.joint_d(t, kLeftKnee).z() &&
               pelvis_z > m.joint_d(t, kRightKnee).z();
    // across points from the person's right to left; the feet point forward. In W (X forward,
    // Y left, Z up) forward x left = up.
    const Vector3d across = m.joint_d(t, kLeftHip) - m.joint_d(t, kRightHip) +
                            m.joint_d(t, kLeftShoulder) - m.joint_d(t, kRightShoulder);
    const Vector3d forward = m.joint_d(t, kLeftFoot) - m.joint_d(t, kLeftAnkle) +
                             m.joint_d(t, kRightFoot) - m.joint_d(t, kRightAnkle);
    left += forward.cross(across).z() > 0;
  }
  std::nth_element(head_heights.begin(), head_heights.begin() + head_heights.size() / 2, head_heights.end());
  s.median_head_height_m = head_heights[head_heights.size() / 2];
  const double T = static_cast<double>(m.num_frames());
  s.frac_foot_near_ground = near / T;
  s.frac_upright = upright / T;
  s.frac_left_on_left = left / T;
  return s;
}

void expect_plausible_person(const Motion& m, const std::string& what) {
  const MotionStats s = motion_stats(m);
  EXPECT_GT(s.median_head_height_m, 1.3) << what;
  EXPECT_LT(s.median_head_height_m, 1.9) << what;
  EXPECT_NEAR(s.min_lowest_foot_m, 0.0, 0.01) << what;
  EXPECT_GT(s.frac_foot_near_ground, 0.5) << what;
  EXPECT_GT(s.frac_upright, 0.8) << what;
  EXPECT_GT(s.frac_left_on_left, 0.95) << what;
}

TEST(BvhImportTest, CmuClipImportsAt30FpsAsAPlausiblePerson) {
  UMF_REQUIRE_FILE(test::kCmuBvh);
  const BvhImportResult r = bvh_import(bvh_read(test::kCmuBvh), {});
  EXPECT_EQ(r.profile, "cmu");
  EXPECT_DOUBLE_EQ(r.scale_m_per_unit, 0.056444);
  EXPECT_DOUBLE_EQ(r.source_fps, 120.0);
  EXPECT_DOUBLE_EQ(r.motion.fps, 30.0);
  EXPECT_NEAR(r.motion.num_frames(), 688, 1);  // 2752 frames at 120 Hz = 22.925 s
  expect_plausible_person(r.motion, "01_01");
  const MotionStats s = motion_stats(r.motion);
  RecordProperty("median_head_height_m", std::to_string(s.median_head_height_m));
  RecordProperty("frac_foot_near_ground", std::to_string(s.frac_foot_near_ground));
}

TEST(BvhImportTest, SecondCmuClipImports) {
  UMF_REQUIRE_FILE(kCmu03Bvh);
  const BvhImportResult r = bvh_import(bvh_read(kCmu03Bvh), {});
  EXPECT_EQ(r.profile, "cmu");
  const MotionStats s = motion_stats(r.motion);
  EXPECT_GT(s.median_head_height_m, 1.3);
  EXPECT_LT(s.median_head_height_m, 1.9);
  EXPECT_NEAR(s.min_lowest_foot_m, 0.0, 0.01);
  EXPECT_GT(s.frac_left_on_left, 0.95);
}

TEST(BvhImportTest, BoxingToesImportsAsAPlausiblePerson) {
  UMF_REQUIRE_FILE(kBoxingBvh);
  const BvhImportResult r = bvh_import(bvh_read(kBoxingBvh), {});
  EXPECT_EQ(r.profile, "mocap21");
  EXPECT_DOUBLE_EQ(r.scale_m_per_unit, 0.01);
  EXPECT_EQ(r.motion.num_frames(), 921);  // 3069 frames at 100 Hz = 30.68 s
  expect_plausible_person(r.motion, "Boxing_Toes");
}

// In the rest pose (all channels zero) the CMU map gives SMPL-like proportions: the spine rises
// in order and the shoulders sit just below the neck, the collars between.
TEST(BvhImportTest, CmuRestPoseHasSmplOrderedSpine) {
  UMF_REQUIRE_FILE(test::kCmuBvh);
  BvhClip clip = bvh_read(test::kCmuBvh);
  std::fill(clip.values.begin(), clip.values.end(), 0.0);
  const Motion m = bvh_to_motion(clip, import_options(30, false));
  auto z = [&](int j) { return m.joint_d(0, j).z() - m.joint_d(0, kPelvis).z(); };
  EXPECT_LT(z(kLeftHip), 0.0);
  EXPECT_LT(0.0, z(kSpine1));
  EXPECT_LT(z(kSpine1), z(kSpine2));
  EXPECT_LT(z(kSpine2), z(kSpine3));
  EXPECT_LT(z(kSpine3), z(kLeftCollar));
  EXPECT_LT(z(kLeftCollar), z(kLeftShoulder));
  EXPECT_LT(z(kLeftShoulder), z(kNeck));
  EXPECT_LT(z(kNeck), z(kHead));
  EXPECT_NEAR(z(kHead), 0.48, 0.03);
  // rest pose: the person faces +X (H's +Z) and the left side is +Y (H's +X)
  EXPECT_GT(m.joint_d(0, kLeftHip).y(), m.joint_d(0, kRightHip).y());
  EXPECT_GT(m.joint_d(0, kLeftFoot).x(), m.joint_d(0, kLeftAnkle).x());
}

// An smpl22 clip built in code: the root moves along H's X at 10 units per frame, 10 Hz.
BvhClip moving_smpl22_clip(int64_t frames, double frame_time_s) {
  BvhClip clip;
  clip.name = "moving.bvh";
  const Skeleton skeleton_H = humanml3d_skeleton(false);
  for (int j = 0; j < kNumJoints; ++j) {
    BvhJoint joint;
    joint.name = std::string(kJointNames[j]);
    joint.parent = kParents[j];
    joint.offset = skeleton_H.offsets[j];
    clip.joints.push_back(joint);
  }
  clip.joints[0].channels = {BvhChannel::kXposition};
  clip.num_channels = 1;
  clip.num_frames = frames;
  clip.frame_time_s = frame_time_s;
  for (int64_t f = 0; f < frames; ++f) clip.values.push_back(10.0 * static_cast<double>(f));
  return clip;
}

TEST(BvhImportTest, ResamplesLinearlyAndConvertsHToW) {
  const BvhClip clip = moving_smpl22_clip(11, 0.1);  // 1 s
  const BvhImportResult r = bvh_import(clip, import_options(30, false, 0.5));
  EXPECT_EQ(r.profile, "smpl22");
  ASSERT_EQ(r.motion.num_frames(), 31);
  for (int64_t k = 0; k < 31; ++k) {
    // H's X is W's Y; 10 units per 0.1 s at 0.5 m per unit = 50 m/s
    const Vector3d pelvis_W = r.motion.joint_d(k, kPelvis);
    EXPECT_NEAR(pelvis_W.y(), 50.0 * static_cast<double>(k) / 30.0, 1e-4) << k;
    EXPECT_NEAR(pelvis_W.x(), 0.0, 1e-6);
    EXPECT_NEAR(pelvis_W.z(), 0.0, 1e-6);
  }
  // H's Y is W's Z: the spine rises in W, scaled by 0.5 (the head bone points forward, H's +Z)
  const double neck_z = r.motion.joint_d(0, kNeck).z();
  EXPECT_NEAR(neck_z, 0.5 * (kRestBoneLengths_m[kSpine1] + kRestBoneLengths_m[kSpine2] +
                             kRestBoneLengths_m[kSpine3] + kRestBoneLengths_m[kNeck]),
              1e-5);
  EXPECT_NEAR(r.motion.joint_d(0, kHead).x(), 0.5 * kRestBoneLengths_m[kHead], 1e-5);
}

TEST(BvhImportTest, FrameCountFollowsDuration) {
  // 2752 frames at 1/120 s: 22.925 s -> floor(687.75) + 1 = 688 at 30 fps, 2752 at 120 fps
  const BvhClip clip = moving_smpl22_clip(2752, 0.0083333);
  EXPECT_EQ(bvh_to_motion(clip, import_options(30)).num_frames(), 688);
  EXPECT_EQ(bvh_to_motion(clip, import_options(120)).num_frames(), 2752);
  EXPECT_EQ(bvh_to_motion(clip, import_options(24)).num_frames(), 551);  // floor(550.2) + 1
}

TEST(BvhImportTest, GroundingPutsTheLowestJointAtZero) {
  const BvhClip clip = moving_smpl22_clip(5, 0.1);
  const Motion raw = bvh_to_motion(clip, import_options(10, false));
  const Motion grounded = bvh_to_motion(clip, import_options(10));
  float raw_min = 1e9f, grounded_min = 1e9f;
  for (int64_t t = 0; t < raw.num_frames(); ++t)
    for (int j = 0; j < kNumJoints; ++j) {
      raw_min = std::min(raw_min, raw.joint(t, j).z());
      grounded_min = std::min(grounded_min, grounded.joint(t, j).z());
    }
  EXPECT_LT(raw_min, -0.5f);  // the feet hang below the root
  EXPECT_FLOAT_EQ(grounded_min, 0.0f);
  EXPECT_NEAR(grounded.joint(3, kHead).z() - raw.joint(3, kHead).z(), -raw_min, 1e-5);
}

TEST(BvhImportTest, BadOptionsAreErrors) {
  const BvhClip clip = moving_smpl22_clip(5, 0.1);
  EXPECT_THROW(bvh_to_motion(clip, import_options(0)), Error);
  EXPECT_THROW(bvh_to_motion(clip, import_options(1e6)), Error);
  EXPECT_THROW(bvh_to_motion(clip, import_options(30, true, -1.0)), Error);
}

TEST(BvhImportTest, InconsistentClipIsAnError) {
  BvhClip clip = moving_smpl22_clip(5, 0.1);
  clip.values.pop_back();
  EXPECT_THROW(bvh_to_motion(clip), Error);
  clip = moving_smpl22_clip(5, 0.1);
  clip.joints[3].parent = 7;  // after itself
  EXPECT_THROW(bvh_to_motion(clip), Error);
}

TEST(BvhImportTest, UnknownSkeletonNamesWhatEachProfileLacks) {
  const BvhClip clip = bvh_parse(kTinyBvh, "tiny.bvh");
  try {
    bvh_import(clip);
    ADD_FAILURE() << "imported an unknown skeleton";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("tiny.bvh: unknown BVH skeleton"), std::string::npos) << m;
    EXPECT_NE(m.find("smpl22 lacks pelvis"), std::string::npos) << m;
    EXPECT_NE(m.find("cmu lacks LeftUpLeg"), std::string::npos) << m;  // Hips is there
    EXPECT_NE(m.find("mocap21 lacks Ab"), std::string::npos) << m;
    EXPECT_LT(m.size(), 400u) << m;  // short
  }
  EXPECT_THROW(bvh_detect_profile(clip), Error);
}

// ---- BvhExportTest: writer and round trips ----

Quaterniond from_zyx_deg(const Vector3d& zyx) {
  return AngleAxisd(deg(zyx[0]), Vector3d::UnitZ()) * AngleAxisd(deg(zyx[1]), Vector3d::UnitY()) *
         AngleAxisd(deg(zyx[2]), Vector3d::UnitX());
}

// Angle in radians of the rotation from a to b; atan2 stays accurate for tiny angles.
double angle_between(const Quaterniond& a, const Quaterniond& b) {
  const Quaterniond d = a.normalized().conjugate() * b.normalized();
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

TEST(BvhExportTest, EulerZyxRecomposesEveryRotation) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int i = 0; i < 1000; ++i) {
    const Quaterniond q = Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
    const Vector3d zyx = bvh_euler_zyx_deg(q);
    EXPECT_LE(std::abs(zyx[1]), 90.0);
    EXPECT_LT(angle_between(from_zyx_deg(zyx), q), 1e-9);
  }
  // at and near gimbal lock (y = +-90 deg)
  for (double y : {90.0, -90.0, 90.0 - 1e-7, -90.0 + 1e-7, 89.999, -89.99999})
    for (double z : {0.0, 35.0, -170.0})
      for (double x : {0.0, 60.0, 179.0}) {
        const Quaterniond q = from_zyx_deg(Vector3d(z, y, x));
        EXPECT_LT(angle_between(from_zyx_deg(bvh_euler_zyx_deg(q)), q), 2e-6) << z << " " << y << " " << x;
      }
}

using test::humanml3d_fixture_W;

double max_joint_error_m(const Motion& a, const Motion& b) {
  EXPECT_EQ(a.num_frames(), b.num_frames());
  double err = 0.0;
  for (int64_t t = 0; t < std::min(a.num_frames(), b.num_frames()); ++t)
    for (int j = 0; j < kNumJoints; ++j) err = std::max(err, (a.joint_d(t, j) - b.joint_d(t, j)).norm());
  return err;
}

Motion reimport(const std::string& bvh_text, double fps, std::string* profile = nullptr) {
  const BvhImportResult r =
      bvh_import(bvh_parse(bvh_text, "export.bvh"), import_options(fps, false));
  if (profile) *profile = r.profile;
  return r.motion;
}

TEST(BvhExportTest, WritesTheSmpl22Hierarchy) {
  UMF_REQUIRE_SHARED_DATA();
  const Motion m = humanml3d_fixture_W();
  const BvhClip clip = bvh_parse(bvh_from_motion(m), "export.bvh");
  ASSERT_EQ(clip.joints.size(), 27u);  // 22 joints + 5 end sites (head, feet, wrists)
  int joint = 0;
  for (const BvhJoint& b : clip.joints) {
    if (b.end_site) {
      EXPECT_LT(b.offset.norm(), 0.2);
      continue;
    }
    const int j = *joint_index(b.name);
    ++joint;
    EXPECT_EQ(b.parent < 0 ? -1 : *joint_index(clip.joints[b.parent].name), kParents[j]);
    const std::vector<BvhChannel> expected =
        j == kPelvis ? std::vector<BvhChannel>{BvhChannel::kXposition, BvhChannel::kYposition,
                                               BvhChannel::kZposition, BvhChannel::kZrotation,
                                               BvhChannel::kYrotation, BvhChannel::kXrotation}
                     : std::vector<BvhChannel>{BvhChannel::kZrotation, BvhChannel::kYrotation,
                                               BvhChannel::kXrotation};
    EXPECT_EQ(b.channels, expected) << b.name;
  }
  EXPECT_EQ(joint, kNumJoints);
  EXPECT_EQ(clip.num_frames, 116);
  EXPECT_DOUBLE_EQ(clip.frame_time_s, 1.0 / 20.0);
  EXPECT_EQ(bvh_detect_profile(clip), "smpl22");
  // offsets are metres in H: the left hip is to the +X side, the spine goes up +Y
  EXPECT_GT(clip.joints[*bvh_find_joint(clip, "left_hip")].offset.x(), 0.05);
  EXPECT_GT(clip.joints[*bvh_find_joint(clip, "spine1")].offset.y(), 0.05);
}

TEST(BvhExportTest, HumanMl3dRoundTripsToAMillimetre) {
  UMF_REQUIRE_SHARED_DATA();
  const Motion m = humanml3d_fixture_W();
  const auto path = test::scratch_dir() / "h3d.bvh";
  bvh_write(path, m);
  const BvhImportResult r = bvh_import(bvh_read(path), import_options(20, false));
  EXPECT_EQ(r.profile, "smpl22");
  EXPECT_DOUBLE_EQ(r.source_fps, 20.0);
  const double err = max_joint_error_m(m, r.motion);
  EXPECT_LT(err, 1e-3);
  RecordProperty("max_error_mm", std::to_string(err * 1e3));
}

// The CMU skeleton has more joints than SMPL (three neck bones, a lower back); the import puts
// the mapped points on one rigid SMPL skeleton, so the very first export round trips exactly.
TEST(BvhExportTest, CmuRoundTripsToAMillimetre) {
  UMF_REQUIRE_FILE(test::kCmuBvh);
  const Motion m0 = bvh_to_motion(bvh_read(test::kCmuBvh), import_options(30));
  std::string profile;
  const Motion m1 = reimport(bvh_from_motion(m0), 30, &profile);
  EXPECT_EQ(profile, "smpl22");
  const double err = max_joint_error_m(m0, m1);
  EXPECT_LT(err, 1e-3);
  RecordProperty("max_error_mm", std::to_string(err * 1e3));
  expect_plausible_person(m1, "CMU after export");
}

// cgspeed's CMU files start with a rest pose (whole-degree rotations); it is not motion, and kept
// it made the first frame step a 15 cm jump of both feet.
TEST(BvhImportTest, DropsTheCmuReferencePose) {
  UMF_REQUIRE_FILE(test::kCmuBvh);
  const BvhClip clip = bvh_read(test::kCmuBvh);
  EXPECT_TRUE(bvh_has_reference_frame(clip));
  const BvhImportResult r = bvh_import(clip, import_options(30));
  EXPECT_TRUE(r.dropped_reference_frame);
  EXPECT_NEAR(static_cast<double>(r.motion.num_frames()), 688.0, 1.0);
  for (int j : {kLeftFoot, kRightFoot, kLeftWrist, kRightWrist})
    EXPECT_LT((r.motion.joint_d(1, j) - r.motion.joint_d(0, j)).norm(), 0.05) << kJointNames[j];
  // a motion file whose first frame is motion keeps it
  const std::string bvh = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition "
                          "Zposition Zrotation Yrotation Xrotation\n End Site\n {\n OFFSET 0 1 0\n }\n}\n"
                          "MOTION\nFrames: 3\nFrame Time: 0.1\n0 0 0 0.5 0 0\n0 0 0 0 0 0\n0 0 0 1 0 0\n";
  EXPECT_FALSE(bvh_has_reference_frame(bvh_parse(bvh, "x.bvh")));
}

TEST(BvhImportTest, ImportedBonesKeepOneLength) {
  UMF_REQUIRE_FILE(test::kCmuBvh);
  const Motion m = bvh_to_motion(bvh_read(test::kCmuBvh), import_options(30));
  for (int j = 1; j < kNumJoints; ++j) {
    double lo = 1e9, hi = 0;
    for (int64_t t = 0; t < m.num_frames(); ++t) {
      const double length = (m.joint_d(t, j) - m.joint_d(t, kParents[j])).norm();
      lo = std::min(lo, length);
      hi = std::max(hi, length);
    }
    EXPECT_LT(hi - lo, 1e-4) << kJointNames[j];
  }
}

TEST(BvhExportTest, RejectsAnInvalidMotion) {
  Motion m(0, 30.0);
  EXPECT_THROW(bvh_from_motion(m), Error);
}

}  // namespace
}  // namespace umf
