// Tests for `umf render`: a retargeted CMU cut renders to a video that ffprobe decodes and a PNG
// still; scenes without qpos (or --skeleton) render as skeletons; bad options and bad scenes
// exit non-zero with one line on stderr and write nothing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "cli_run.h"
#include "fixtures.h"
#include "test_paths.h"
#include "umf/motion/io.h"
#include "umf/motion/scene_io.h"

namespace umf {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;
namespace fs = std::filesystem;
using test::run_umf;
using test::RunResult;

// dir/cut.npz (imported) and dir/cut_q.npz (retargeted).
void import_and_retarget(const fs::path& dir) {
  RunResult r = run_umf(
      "import bvh " + test::cmu_bvh_cut(dir, 12).string() + " --out " + (dir / "cut.npz").string(),
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_umf("retarget " + (dir / "cut.npz").string() + " --out " + (dir / "cut_q.npz").string(),
              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
}

// "width,height,frames" of a video's (or still's) first stream, as ffprobe decodes it.
std::string probe(const fs::path& file) {
  return test::shell_output(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=width,height,nb_read_frames -of csv=p=0 " +
      file.string() + " 2>&1");
}

TEST(RenderCliTest, RetargetedSceneRendersTheHumanoidsToAVideoAndAStill) {
  const fs::path dir = test::scratch_dir();
  import_and_retarget(dir);
  const fs::path video = dir / "out" / "cut.mp4", still = dir / "out" / "cut.png";
  RunResult r = run_umf("render " + (dir / "cut_q.npz").string() + " --out " + video.string() +
                            " --png " + still.string() + " --frame 2 --width 320 --height 240",
                        dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("3 frames of"));
  EXPECT_THAT(r.out, HasSubstr("humanoids"));
  EXPECT_THAT(r.err, HasSubstr("100% 3/3 frames"));  // the progress (no terminal: lines)
  EXPECT_EQ(probe(video), "320,240,3\n");
  EXPECT_EQ(probe(still), "320,240,1\n");
  // the camera options and --frames
  r = run_umf("render " + (dir / "cut_q.npz").string() + " --out " + video.string() +
                  " --camera fixed --frames 2 --width 64 --height 48 --quiet",
              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, Not(HasSubstr("frames"))) << r.err;  // no progress
  EXPECT_EQ(probe(video), "64,48,2\n");
}

// --physics draws the simulated humanoids: a scene without qpos is retargeted and simulated
// first; the frames differ from the kinematic ones (the simulation is not the reference).
TEST(RenderCliTest, PhysicsRendersTheSimulatedHumanoids) {
  const fs::path dir = test::scratch_dir();
  import_and_retarget(dir);
  const fs::path kinematic = dir / "k.png", simulated = dir / "s.png", video = dir / "p.mp4";
  RunResult r = run_umf("render " + (dir / "cut_q.npz").string() + " --png " + kinematic.string() +
                            " --frame 2 --width 64 --height 48",
                        dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_umf("render " + (dir / "cut.npz").string() + " --physics --png " + simulated.string() +
                  " --frame 2 --width 64 --height 48 --out " + video.string() + " --quiet",
              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(probe(video), "64,48,3\n");
  EXPECT_EQ(probe(simulated), "64,48,1\n");
  EXPECT_NE(test::slurp(kinematic), test::slurp(simulated));
  r = run_umf("render " + (dir / "cut_q.npz").string() + " --unassisted --out " + video.string(),
              dir);
  EXPECT_EQ(r.exit_code, 2);  // --unassisted needs --physics
}

TEST(RenderCliTest, ScenesWithoutQposAndSkeletonFlagRenderSkeletons) {
  const fs::path dir = test::scratch_dir();
  import_and_retarget(dir);
  for (const std::string args : {"cut.npz", "cut_q.npz --skeleton"}) {
    SCOPED_TRACE(args);
    const fs::path still = dir / "skeleton.png";
    RunResult r = run_umf("render " + (dir / args).string() + " --png " + still.string() +
                              " --width 96 --height 64 --scene-file " +
                              (test::source_dir() / "scenes" / "step.xml").string(),
                          dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.out, HasSubstr("skeletons"));
    EXPECT_EQ(probe(still), "96,64,1\n");
    fs::remove(still);
  }
}

TEST(RenderCliTest, BadInputExitsNonZeroWithOneLineAndWritesNothing) {
  const fs::path dir = test::scratch_dir();
  import_and_retarget(dir);
  const std::string scene = (dir / "cut_q.npz").string();
  struct Case {
    std::string args;
    int exit_code;
    std::string message;  // the start of stderr's one line ("" for CLI11's usage errors)
  };
  Scene stale = scene_read(dir / "cut_q.npz");
  stale.extra_meta["humanoids"][0] = "<mujoco/>";
  scene_write(dir / "stale.npz", stale);
  const std::string d = dir.string() + "/";  // umf runs in the test's folder, not in dir
  const std::vector<Case> cases = {
      {scene, 2, "render: give --out VIDEO.mp4 and/or --png STILL.png"},
      {scene + " --out " + d + "v.mp4 --camera sideways", 2, ""},
      {scene + " --out " + d + "v.mp4 --width 0", 2, ""},
      {scene + " --out " + d + "v.mp4 --height 5000", 2, ""},
      {scene + " --frame 1 --out " + d + "v.mp4", 2, ""},  // --frame needs --png
      {scene + " --png " + d + "s.png --frame 3", 1,
       "--frame 3: out of range (" + scene + " has 3 frames"},
      {scene + " --out " + d + "v.mp4 --width 65", 1,
       d + "v.mp4: video size 65 x 480 must be even"},
      {scene + " --out /dev/null/v.mp4", 1, "/dev/null/v.mp4: cannot create folder"},
      {scene + " --out " + d + "v.unknownext", 1, d + "v.unknownext: ffmpeg"},
      {(dir / "missing.npz").string() + " --out " + d + "v.mp4", 1, (dir / "missing.npz").string()},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const RunResult r = run_umf("render " + c.args, dir);
    EXPECT_EQ(r.exit_code, c.exit_code) << r.err;
    if (c.exit_code == 2) {
      EXPECT_THAT(r.err, StartsWith(c.message));
      continue;
    }
    // the error is stderr's last line (warnings or progress may come before it), and one line
    const size_t at = r.err.find("umf: error: ");
    EXPECT_THAT(r.err.substr(at == std::string::npos ? 0 : at),
                StartsWith("umf: error: " + c.message));
    EXPECT_EQ(r.err.find('\n', at), r.err.size() - 1) << r.err;
  }
  // no EGL vendor library (libglvnd finds none): an error, not a crash
  RunResult no_egl = run_umf("render " + scene + " --png " + d + "s.png", dir,
                             "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json");
  EXPECT_EQ(no_egl.exit_code, 1) << no_egl.err;
  EXPECT_THAT(no_egl.err, HasSubstr("umf: error: render: no EGL display ("));
  // a stale humanoid (another version's retarget): solved again, with a warning
  const RunResult r = run_umf("render " + d + "stale.npz --png " + d + "stale.png", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("stored humanoid differs from the one its joints give"));
  fs::remove(dir / "stale.png");
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name == "cut.bvh" || name == "cut.npz" || name == "cut_q.npz" ||
                name == "stale.npz" || name.rfind("std", 0) == 0)
        << "left behind: " << name;
  }
}

}  // namespace
}  // namespace umf
