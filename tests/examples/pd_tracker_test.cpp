// Tests for examples/pd_controller/pd_tracker.cpp: the CMU clip 01_01 (its first 3 s and the
// whole 23 s), retargeted as `umf retarget` does and sent through the wire format (scene_header,
// encode_frame / decode_frame) without a network, is tracked within bounds, and two copies of it
// in one model are each tracked as the clip alone; the first frame starts on the reference; a
// reference with the left knee bent 0.5 rad off, or the joints of one second later, gives a
// clearly larger error; the hinge PD alone (no harness) lets the humanoid fall; scenes and frames
// that are not retargeted are refused with a message; two runs give identical numbers.
#include "pd_tracker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "errors.h"
#include "fixtures.h"
#include "test_paths.h"
#include "umf/bridge/protocol.h"
#include "umf/motion/importers.h"
#include "umf/retarget/hinges.h"
#include "umf/retarget/ik.h"

namespace umf::example {
namespace {

constexpr int kCutFrames = 361;  // 3 s of the 120 Hz clip: 90 frames once imported at 30 fps

example::PdTrackerOptions tracker_options() {
  PdTrackerOptions o;
  o.scene_file = test::source_dir() / "scenes" / "flat.xml";
  o.template_dir = test::source_dir() / "models" / "humanoid";
  return o;
}

// The scene with the extra arrays and meta keys that `umf retarget` adds (cli/cmd_retarget.cpp).
Scene retargeted(Scene scene) {
  const std::vector<RetargetResult> results =
      retarget_scene(scene, RetargetOptions{}, tracker_options().template_dir);
  const int64_t N = scene.num_people(), T = scene.num_frames();
  NpyArray qpos, qvel, error;
  qpos.shape = {N, T, kHumanoidNq};
  qvel.shape = {N, T, kHumanoidNv};
  error.shape = {N, T, kNumJoints};  // streamed as a frame array after qpos / qvel
  nlohmann::json recipes = nlohmann::json::array();
  for (const RetargetResult& r : results) {
    qpos.data.insert(qpos.data.end(), r.qpos.begin(), r.qpos.end());
    qvel.data.insert(qvel.data.end(), r.qvel.begin(), r.qvel.end());
    error.data.insert(error.data.end(), r.error_m.begin(), r.error_m.end());
    recipes.push_back(recipe_json(r.recipe));
  }
  scene.extra_arrays["qpos"] = std::move(qpos);
  scene.extra_arrays["qvel"] = std::move(qvel);
  scene.extra_arrays["retarget_error_m"] = std::move(error);
  scene.extra_meta["humanoid_recipes"] = std::move(recipes);
  scene.extra_meta["qpos_names"] = humanoid_qpos_names();
  scene.extra_meta["qvel_names"] = humanoid_qvel_names();
  return scene;
}

// A retargeted scene as a subscriber sees it: its header and every frame, decoded.
struct Streamed {
  Scene scene;
  bridge::SceneHeader header;
  std::vector<bridge::DecodedFrame> frames;  // (T)
};

Streamed streamed(Scene scene) {
  Streamed s;
  s.scene = retargeted(std::move(scene));
  const auto trajectories = bridge::scene_trajectories(s.scene, "test");
  s.header = bridge::scene_header(s.scene, "cmu", &*trajectories, "test");
  for (int64_t t = 0; t < s.scene.num_frames(); ++t) {
    const bridge::EncodedFrame e =
        bridge::encode_frame(s.scene, &*trajectories, t, t, t / s.scene.fps());
    s.frames.push_back(bridge::decode_frame(e.header, e.payload, "test"));
  }
  return s;
}

// The first 3 s of the CMU clip, retargeted once for the whole binary.
const Streamed& cmu() {
  static const Streamed s =
      streamed(import_bvh(test::cmu_bvh_cut(test::scratch_dir(), kCutFrames), BvhImportOptions{}));
  return s;
}

// Figures of one run, averaged over its frames.
struct RunFigures {
  std::vector<TrackingStep> steps;
  double site_mean_m = 0.0, site_max_m = 0.0, hinge_mean_rad = 0.0, root_mean_m = 0.0;
  double harness_mean = 0.0;
};

RunFigures track(const bridge::SceneHeader& header, const std::vector<bridge::DecodedFrame>& frames,
                 const PdTrackerOptions& options = tracker_options()) {
  PdTracker tracker(header, options);
  RunFigures r;
  for (const bridge::DecodedFrame& f : frames) {
    r.steps.push_back(tracker.step(f));
    const PersonTracking& p = r.steps.back().persons[0];
    r.site_mean_m += p.site_error_m / frames.size();
    r.site_max_m = std::max(r.site_max_m, p.site_error_m);
    r.hinge_mean_rad += p.hinge_error_rad / frames.size();
    r.root_mean_m += p.root_error_m / frames.size();
    r.harness_mean += p.harness_force_ratio / frames.size();
  }
  return r;
}

void print(const char* what, const RunFigures& r) {
  std::printf(
      "%s: joints mean %.1f mm (max %.1f), hinges mean %.2f deg, root mean %.1f mm, harness mean "
      "%.3f body weights\n",
      what, 1e3 * r.site_mean_m, 1e3 * r.site_max_m, r.hinge_mean_rad * 180.0 / M_PI,
      1e3 * r.root_mean_m, r.harness_mean);
}

// Frames whose qpos has the left knee's flexion hinge (y) bent by `rad`; joints unchanged.
std::vector<bridge::DecodedFrame> knee_bent(std::vector<bridge::DecodedFrame> frames, double rad) {
  const std::vector<std::string> names = humanoid_qpos_names();
  const auto k = std::find(names.begin(), names.end(), "left_knee_y") - names.begin();
  for (bridge::DecodedFrame& f : frames) f.qpos[k] += static_cast<float>(rad);
  return frames;
}

TEST(PdTrackerTest, TracksTheCmuClipWithinBounds) {
  const Streamed& s = cmu();
  ASSERT_EQ(s.frames.size(), 90u);
  const RunFigures r = track(s.header, s.frames);
  print("CMU 01_01, first 3 s", r);
  for (const TrackingStep& step : r.steps) {
    const PersonTracking& p = step.persons[0];
    ASSERT_TRUE(std::isfinite(p.site_error_m) && std::isfinite(p.hinge_error_rad) &&
                std::isfinite(p.root_error_m) && std::isfinite(p.harness_force_ratio))
        << "frame " << step.frame_index;
    EXPECT_LT(p.site_error_m, 0.12) << "frame " << step.frame_index;
  }
  EXPECT_LT(r.site_mean_m, 0.06);
  EXPECT_LT(r.root_mean_m, 0.05);
  EXPECT_LT(r.harness_mean, 1.0);  // the feet carry most of the weight
  EXPECT_GT(r.harness_mean, 0.0);
}

// The whole clip (23 s: forward jumps, a turn) stays tracked: nothing falls behind for good.
TEST(PdTrackerTest, TracksTheWholeCmuClip) {
  const Streamed s = streamed(import_bvh(test::kCmuBvh, BvhImportOptions{}));
  const RunFigures r = track(s.header, s.frames);
  print("CMU 01_01, whole clip", r);
  EXPECT_LT(r.site_mean_m, 0.06);
  EXPECT_LT(r.site_max_m, 0.15);
  EXPECT_LT(r.harness_mean, 1.0);
}

// Two people 1.5 m apart (the clip and its copy) are tracked in one model, each like alone.
TEST(PdTrackerTest, TwoPeopleTrackedLikeOne) {
  const Streamed& one = cmu();
  Scene pair;
  pair.people = {
      import_bvh(test::cmu_bvh_cut(test::scratch_dir(), kCutFrames), BvhImportOptions{}).people[0]};
  pair.people.push_back(pair.people[0]);
  for (int64_t t = 0; t < pair.people[1].num_frames(); ++t)
    for (int j = 0; j < kNumJoints; ++j) pair.people[1].joint(t, j).y() += 1.5f;
  const Streamed s = streamed(std::move(pair));
  PdTracker tracker(s.header, tracker_options());
  ASSERT_EQ(tracker.num_people(), 2);
  const RunFigures alone = track(one.header, one.frames);
  double site_mean_m[2] = {0.0, 0.0};
  for (const bridge::DecodedFrame& f : s.frames) {
    const TrackingStep step = tracker.step(f);
    for (int i = 0; i < 2; ++i) site_mean_m[i] += step.persons[i].site_error_m / s.frames.size();
  }
  std::printf("two people: joints mean %.1f mm and %.1f mm (alone %.1f mm)\n", 1e3 * site_mean_m[0],
              1e3 * site_mean_m[1], 1e3 * alone.site_mean_m);
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(site_mean_m[i], alone.site_mean_m, 0.002) << i;
}

TEST(PdTrackerTest, FirstFrameStartsOnTheReference) {
  const Streamed& s = cmu();
  PdTracker tracker(s.header, tracker_options());
  EXPECT_EQ(tracker.num_people(), 1);
  EXPECT_EQ(tracker.steps_per_frame(), 15);  // 1/450 s at 30 fps
  EXPECT_NEAR(tracker.timestep_s(), 1.0 / 450.0, 1e-15);
  const TrackingStep first = tracker.step(s.frames[0]);
  EXPECT_TRUE(first.initialised);
  EXPECT_LT(first.persons[0].hinge_error_rad, 1e-6);  // float32 on the wire
  EXPECT_LT(first.persons[0].root_error_m, 1e-6);
  EXPECT_LT(first.persons[0].site_error_m, 0.005);  // the retarget error alone
  const TrackingStep second = tracker.step(s.frames[1]);
  EXPECT_FALSE(second.initialised);
  EXPECT_NEAR(second.sim_time_s, 1.0 / 30.0, 1e-12);
  tracker.reset();
  EXPECT_TRUE(tracker.step(s.frames[50]).initialised);
}

TEST(PdTrackerTest, WrongReferenceGivesALargerError) {
  const Streamed& s = cmu();
  const RunFigures right = track(s.header, s.frames);
  const RunFigures bent = track(s.header, knee_bent(s.frames, 0.5));
  print("left knee bent 0.5 rad off", bent);
  EXPECT_GT(bent.site_mean_m, right.site_mean_m + 0.015);
  // the joints of one second later against the qpos of now
  std::vector<bridge::DecodedFrame> late(s.frames.begin(), s.frames.begin() + 60);
  for (size_t t = 0; t < late.size(); ++t) late[t].joints = s.frames[t + 30].joints;
  const RunFigures shifted = track(s.header, late);
  print("joints 1 s ahead of the qpos", shifted);
  EXPECT_GT(shifted.site_mean_m, 2.0 * right.site_mean_m);
}

TEST(PdTrackerTest, HingePdAloneFalls) {
  const Streamed& s = cmu();
  PdTrackerOptions o = tracker_options();
  o.harness = false;
  const RunFigures alone = track(s.header, s.frames, o);
  print("no harness", alone);
  const auto fallen = std::find_if(alone.steps.begin(), alone.steps.end(), [](const auto& step) {
    return step.persons[0].site_error_m > 0.1;
  });
  ASSERT_NE(fallen, alone.steps.end());
  std::printf("no harness: joints 100 mm off at %.2f s\n", fallen->sim_time_s);
  EXPECT_EQ(alone.harness_mean, 0.0);
  const RunFigures held = track(s.header, s.frames);
  EXPECT_GT(alone.steps.back().persons[0].root_error_m, 0.2);  // fallen over or lying
  EXPECT_GT(alone.site_mean_m, 2.0 * held.site_mean_m);
}

TEST(PdTrackerTest, Deterministic) {
  const Streamed& s = cmu();
  const std::vector<bridge::DecodedFrame> some(s.frames.begin(), s.frames.begin() + 30);
  const RunFigures a = track(s.header, some);
  const RunFigures b = track(s.header, some);
  ASSERT_EQ(a.steps.size(), b.steps.size());
  for (size_t t = 0; t < a.steps.size(); ++t) {
    const PersonTracking& p = a.steps[t].persons[0];
    const PersonTracking& q = b.steps[t].persons[0];
    EXPECT_EQ(p.site_error_m, q.site_error_m) << t;
    EXPECT_EQ(p.hinge_error_rad, q.hinge_error_rad) << t;
    EXPECT_EQ(p.root_error_m, q.root_error_m) << t;
    EXPECT_EQ(p.harness_force_ratio, q.harness_force_ratio) << t;
  }
}

TEST(PdTrackerTest, ScenesThatAreNotRetargetedAreRefused) {
  const Streamed& s = cmu();
  bridge::SceneHeader no_qpos = bridge::scene_header(s.scene, "plain", nullptr, "test");
  EXPECT_EQ(test::error_of([&] { PdTracker(no_qpos, tracker_options()); }),
            "scene 'plain': not retargeted: its header has no qpos (run `umf retarget` on the "
            "file)");
  bridge::SceneHeader no_recipes = s.header;
  no_recipes.humanoid_recipes = nullptr;
  EXPECT_EQ(test::error_of([&] { PdTracker(no_recipes, tracker_options()); }),
            "scene 'cmu': no humanoid_recipes for its 1 person(s) in the header (retarget it "
            "again with `umf retarget`)");
}

TEST(PdTrackerTest, FramesThatDoNotFitAreRefused) {
  const Streamed& s = cmu();
  PdTracker tracker(s.header, tracker_options());
  bridge::DecodedFrame plain = s.frames[3];
  plain.header.flags = 0;
  plain.header.nq = plain.header.nv = 0;
  plain.qpos.clear();
  plain.qvel.clear();
  EXPECT_EQ(test::error_of([&] { tracker.step(plain); }),
            "scene 'cmu': frame 3: carries no qpos (the scene is not retargeted)");
}

}  // namespace
}  // namespace umf::example
