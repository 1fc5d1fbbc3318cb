// Tests for `umf score`: a CMU cut scores plausible with the documented JSON keys (kinematic,
// --physics assisted, --unassisted), per-frame CSV, the physics-corrected scene; the same cut
// lifted 0.3 m into the air scores implausible naming the failed checks; bad input exits
// non-zero with one line and writes nothing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_run.h"
#include "fixtures.h"
#include "test_paths.h"
#include "umf/motion/io.h"
#include "umf/motion/scene_io.h"

namespace umf {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;
using test::run_umf;
using test::RunResult;

// dir/cut.npz: the first 2 s of the CMU clip (60 frames at 30 fps), not retargeted.
fs::path imported_cut(const fs::path& dir) {
  const RunResult r = run_umf(
      "import bvh " + test::cmu_bvh_cut(dir, 240).string() + " --out " + (dir / "cut.npz").string(),
      dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return dir / "cut.npz";
}

nlohmann::json read_json(const fs::path& path) { return nlohmann::json::parse(test::slurp(path)); }

TEST(ScoreCliTest, KinematicReportJsonAndCsv) {
  const fs::path dir = test::scratch_dir();
  const fs::path cut = imported_cut(dir);
  const RunResult r = run_umf("score " + cut.string() + " --json " + (dir / "r.json").string() +
                                  " --csv " + (dir / "f.csv").string(),
                              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("retargeted 1 person(s)"));
  EXPECT_THAT(r.out, HasSubstr("penetration_mm"));
  EXPECT_THAT(r.out, HasSubstr("verdict: plausible"));
  const nlohmann::json j = read_json(dir / "r.json");
  ASSERT_EQ(j["persons"].size(), 1u);
  for (const char* key : {"penetration_mm", "float_mm", "skate_ratio", "skate_mm", "jitter",
                          "balance_outside_ratio", "retarget_error_mm"})
    EXPECT_TRUE(j["persons"][0][key].is_number()) << key;
  EXPECT_FALSE(j["persons"][0].contains("physics"));
  for (const char* key :
       {"interperson_contact_ratio", "interperson_max_depth_mm", "interperson_mean_depth_mm"})
    EXPECT_TRUE(j["scene"][key].is_number()) << key;
  EXPECT_EQ(j["verdict"], "plausible");
  EXPECT_TRUE(j["failed"].empty());
  EXPECT_LT(j["persons"][0]["retarget_error_mm"].get<double>(), 5.0);
  // CSV: a header and one row per frame
  std::istringstream csv(test::slurp(dir / "f.csv"));
  std::string header, row;
  std::getline(csv, header);
  EXPECT_THAT(header, HasSubstr("frame,time_s,p0_lowest_z_mm"));
  int rows = 0;
  while (std::getline(csv, row)) ++rows;
  EXPECT_EQ(rows, 60);
}

TEST(ScoreCliTest, PhysicsAssistedUnassistedAndCorrectedScene) {
  const fs::path dir = test::scratch_dir();
  const fs::path cut = imported_cut(dir);
  RunResult r = run_umf("score " + cut.string() + " --physics --json " + (dir / "a.json").string() +
                            " --out " + (dir / "phys.npz").string(),
                        dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json a = read_json(dir / "a.json")["persons"][0]["physics"];
  for (const char* key : {"residual_force_ratio", "residual_force_peak_ratio", "mpjpe_mm"})
    EXPECT_TRUE(a[key].is_number()) << key;
  EXPECT_LT(a["residual_force_ratio"].get<double>(), 0.4);
  EXPECT_LT(a["mpjpe_mm"].get<double>(), 30.0);
  const Scene input = scene_read(cut), corrected = scene_read(dir / "phys.npz");
  ASSERT_EQ(corrected.num_people(), 1);
  ASSERT_EQ(corrected.num_frames(), input.num_frames());
  EXPECT_EQ(corrected.extra_arrays.at("qpos").shape, (std::vector<int64_t>{1, 60, 70}));
  EXPECT_TRUE(corrected.extra_meta["physics"]["assisted"].get<bool>());
  double sum = 0.0;  // simulated joints near the captured ones (mpjpe), not equal to them
  for (size_t k = 0; k < input.people[0].p_W.size(); ++k)
    sum += std::abs(corrected.people[0].p_W[k] - input.people[0].p_W[k]);
  EXPECT_GT(sum, 0.0);
  // the corrected scene scores again (its stored humanoids match)
  r = run_umf("score " + (dir / "phys.npz").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, Not(HasSubstr("retargeted")));
  EXPECT_THAT(r.err, Not(HasSubstr("warning")));

  r = run_umf(
      "score " + cut.string() + " --physics --unassisted --json " + (dir / "u.json").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json u = read_json(dir / "u.json")["persons"][0]["physics"];
  EXPECT_TRUE(u["success"].is_boolean());
  EXPECT_TRUE(u["survival_s"].is_number());
  EXPECT_LE(u["survival_s"].get<double>(), 59.0 / 30.0 + 1e-9);
}

TEST(ScoreCliTest, FloatingSceneIsImplausible) {
  const fs::path dir = test::scratch_dir();
  Scene scene = scene_read(imported_cut(dir));
  motion_shift_z(scene.people[0], 0.3f);
  scene_write(dir / "up.npz", scene);
  const RunResult r = run_umf(
      "score " + (dir / "up.npz").string() + " --physics --json " + (dir / "r.json").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("verdict: implausible"));
  const nlohmann::json j = read_json(dir / "r.json");
  EXPECT_EQ(j["verdict"], "implausible");
  // 300 mm less what the humanoid's sole takes from the data's toe height (at most 40 mm)
  EXPECT_NEAR(j["persons"][0]["float_mm"].get<double>(), 280.0, 30.0);
  std::string failed = j["failed"].dump();
  EXPECT_THAT(failed, HasSubstr("float_mm"));
  EXPECT_THAT(failed, HasSubstr("physics.residual_force_ratio"));
  EXPECT_GT(j["persons"][0]["physics"]["residual_force_ratio"].get<double>(), 0.8);
}

TEST(ScoreCliTest, BadInputOneLineAndNothingWritten) {
  const fs::path dir = test::scratch_dir();
  RunResult r = run_umf(
      "score " + (dir / "missing.npz").string() + " --json " + (dir / "r.json").string(), dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("missing.npz"));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "r.json"));
  const fs::path cut = imported_cut(dir);
  r = run_umf("score " + cut.string() + " --out " + (dir / "o.npz").string(), dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("add --physics"));
  EXPECT_FALSE(fs::exists(dir / "o.npz"));
  r = run_umf("score " + cut.string() + " --unassisted", dir);
  EXPECT_EQ(r.exit_code, 2);
  r = run_umf("score " + cut.string() + " --json " + (dir / "no" / "such" / "x.json").string() +
                  " --scene-file " + (dir / "none.xml").string(),
              dir);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(fs::exists(dir / "no"));
}

}  // namespace
}  // namespace umf
