// Tests for importers.cpp: HumanML3D and InterHuman into scenes.
#include "umf/motion/importers.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "test_paths.h"
#include "umf/motion/error.h"
#include "umf/motion/npy.h"

namespace umf {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

TEST(ImportersTest, HumanMl3dJointsMatchTheSourceAfterTheAxisChange) {
  UMF_REQUIRE_SHARED_DATA();
  const auto dir = test::shared_data_dir() / "humanml3d";
  const NpyArray source = npy_read(dir / "000000_new_joints.npy");
  const Scene scene = import_humanml3d(dir / "000000_new_joints.npy", dir / "000000_texts.txt");
  ASSERT_EQ(scene.num_people(), 1);
  ASSERT_EQ(scene.num_frames(), 116);
  EXPECT_EQ(scene.fps(), 20.0);
  const Motion& m = scene.people[0];
  double max_error = 0;
  for (int64_t t = 0; t < 116; ++t)
    for (int j = 0; j < kNumJoints; ++j) {
      const double* p_H = &source.data[(t * kNumJoints + j) * 3];
      // (x, y, z) in H is (z, x, y) in W.
      max_error = std::max({max_error, std::abs(m.joint(t, j).x() - p_H[2]),
                            std::abs(m.joint(t, j).y() - p_H[0]), std::abs(m.joint(t, j).z() - p_H[1])});
    }
  EXPECT_LE(max_error, 1e-6);
  ASSERT_EQ(scene.texts.size(), 4u);
  EXPECT_EQ(scene.texts[0], "a man kicks something or someone with his left leg.");
  EXPECT_EQ(scene.source["kind"], "humanml3d");
  // Upright: head above pelvis above the ground.
  EXPECT_GT(m.joint(0, kHead).z(), m.joint(0, kPelvis).z());
  EXPECT_NEAR(motion_height_m(m), 1.5, 0.2);
}

TEST(ImportersTest, CaptionsParseSpansAndRejectBadLines) {
  const auto captions = humanml3d_parse_captions(
      "a person walks.#a/DET person/NOUN walk/VERB#0.0#0.0\n\nthen sits.#then/ADV sit/VERB#1.5#4.0\n", "t.txt");
  ASSERT_EQ(captions.size(), 2u);
  EXPECT_EQ(captions[1].text, "then sits.");
  EXPECT_DOUBLE_EQ(captions[1].start_s, 1.5);
  EXPECT_DOUBLE_EQ(captions[1].end_s, 4.0);
  EXPECT_THAT([] { humanml3d_parse_captions("no hashes here\n", "t.txt"); },
              ThrowsMessage<Error>(HasSubstr("t.txt: line 1")));
  EXPECT_THAT([] { humanml3d_parse_captions("a#b#x#0\n", "t.txt"); },
              ThrowsMessage<Error>(HasSubstr("bad time 'x'")));
  EXPECT_THAT([] { humanml3d_parse_captions("a#b#3#1\n", "t.txt"); },
              ThrowsMessage<Error>(HasSubstr("ends before it starts")));
  EXPECT_THAT([] { humanml3d_parse_captions("\n\n", "t.txt"); },
              ThrowsMessage<Error>(HasSubstr("no captions")));
}

TEST(ImportersTest, InterHumanRawFrameIsARotationAboutZ) {
  // Raw Z-up stays Z-up, and the horizontal axes turn by a quarter turn without mirroring.
  const Eigen::Vector3d forward = interhuman_raw_to_world({0, 1, 0});
  const Eigen::Vector3d up = interhuman_raw_to_world({0, 0, 1});
  EXPECT_TRUE(up.isApprox(Eigen::Vector3d(0, 0, 1)));
  EXPECT_TRUE(forward.isApprox(Eigen::Vector3d(-1, 0, 0)) || forward.isApprox(Eigen::Vector3d(1, 0, 0)));
  const Eigen::Vector3d ex = interhuman_raw_to_world({1, 0, 0});
  EXPECT_NEAR(ex.cross(forward).dot(up), 1.0, 1e-12);  // det +1: no mirroring
}

NpyArray interhuman_person(int64_t frames, double x_offset, double floor_z) {
  NpyArray a;
  a.shape = {frames, kInterHumanColumns};
  a.data.assign(frames * kInterHumanColumns, 0.0);
  for (int64_t t = 0; t < frames; ++t)
    for (int j = 0; j < kInterHumanJoints; ++j) {
      double* p = &a.data[t * kInterHumanColumns + j * 3];
      p[0] = x_offset + 0.01 * t;
      p[1] = 0.02 * j;
      p[2] = floor_z + 0.05 * j;
    }
  return a;
}

TEST(ImportersTest, InterHumanTwoPersonsShareOneGroundedFrame) {
  const auto dir = test::scratch_dir();
  npy_write(dir / "p1.npy", interhuman_person(12, 0.0, 0.3));
  npy_write(dir / "p2.npy", interhuman_person(12, 1.0, 0.2));
  const Scene scene = import_interhuman({dir / "p1.npy", dir / "p2.npy"}, std::nullopt);
  ASSERT_EQ(scene.num_people(), 2);
  EXPECT_EQ(scene.fps(), 30.0);
  // One shift for both: the lower person touches z = 0, the other keeps its 0.1 m.
  EXPECT_NEAR(scene.people[1].joint(0, 0).z(), 0.0, 1e-6);
  EXPECT_NEAR(scene.people[0].joint(0, 0).z(), 0.1, 1e-6);
  // Relative placement kept: raw x offset 1 m becomes a W offset of 1 m along Y.
  EXPECT_NEAR(scene.people[1].joint(0, 0).y() - scene.people[0].joint(0, 0).y(), 1.0, 1e-6);
}

TEST(ImportersTest, InterHumanRejectsWrongShapesAndLengths) {
  const auto dir = test::scratch_dir();
  NpyArray narrow;
  narrow.shape = {5, 186};
  narrow.data.assign(5 * 186, 0.0);
  npy_write(dir / "narrow.npy", narrow);
  EXPECT_THAT([&] { import_interhuman({dir / "narrow.npy"}, std::nullopt); },
              ThrowsMessage<Error>(HasSubstr("(T, 492)")));
  npy_write(dir / "a.npy", interhuman_person(10, 0, 0));
  npy_write(dir / "b.npy", interhuman_person(11, 0, 0));
  EXPECT_THAT([&] { import_interhuman({dir / "a.npy", dir / "b.npy"}, std::nullopt); },
              ThrowsMessage<Error>(HasSubstr("the first person has 10")));
}

}  // namespace
}  // namespace umf
