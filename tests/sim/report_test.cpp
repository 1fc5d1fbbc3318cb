// Tests for report.cpp: checks against thresholds, the verdict and the failed list, balance
// reported but not judged, the inter-person check only for several persons, physics checks
// (assisted residual, unassisted success), the JSON keys, the table and the CSV.
#include "umf/sim/report.h"

#include <gtest/gtest.h>

#include <sstream>

#include "cli_run.h"
#include "test_paths.h"

namespace umf {
namespace {

KinematicScore scores(int persons, int64_t frames) {
  KinematicScore k;
  k.num_frames = frames;
  k.fps = 30.0;
  k.persons.resize(persons);
  for (PersonKinematicScore& p : k.persons) {
    p.frames.resize(frames);
    p.has_reference = true;
  }
  k.scene.depth_m.assign(frames, 0.0);
  return k;
}

TEST(ReportTest, CleanScoresArePlausible) {
  const PlausibilityReport r = make_report("a.npz", scores(1, 3), std::nullopt);
  EXPECT_TRUE(r.plausible);
  EXPECT_TRUE(r.failed.empty());
  const nlohmann::ordered_json j = report_json(r);
  EXPECT_EQ(j["verdict"], "plausible");
  EXPECT_EQ(j["file"], "a.npz");
  EXPECT_FALSE(j["persons"][0].contains("physics"));
  for (const auto& c : j["checks"]) EXPECT_NE(c["name"], "interperson_max_depth_mm");  // 1 person
  EXPECT_NE(report_table(r).find("verdict: plausible"), std::string::npos);
}

TEST(ReportTest, EachJudgedCheckCanFailAndBalanceIsOnlyReported) {
  KinematicScore k = scores(2, 3);
  k.persons[1].float_mm = 52.0;  // above 40
  k.persons[0].balance_outside_ratio = 1.0;
  k.scene.interperson_max_depth_mm = 80.0;  // above 60
  const PlausibilityReport r = make_report("b.npz", k, std::nullopt);
  EXPECT_FALSE(r.plausible);
  ASSERT_EQ(r.failed.size(), 2u);
  EXPECT_EQ(r.failed[0], "person 1: float_mm 52 > 40");
  EXPECT_EQ(r.failed[1], "scene: interperson_max_depth_mm 80 > 60");
  const std::string table = report_table(r);
  EXPECT_NE(table.find("FAIL"), std::string::npos);
  EXPECT_NE(table.find("info"), std::string::npos);
  const nlohmann::ordered_json j = report_json(r);
  bool balance_seen = false;
  for (const auto& c : j["checks"])
    if (c["name"] == "balance_outside_ratio") {
      balance_seen = true;
      EXPECT_FALSE(c["judged"].get<bool>());
      EXPECT_TRUE(c["threshold"].is_null());
    }
  EXPECT_TRUE(balance_seen);
}

TEST(ReportTest, PhysicsChecks) {
  PhysicsResult p;
  p.num_frames = 3;
  p.fps = 30.0;
  p.persons.resize(1);
  p.persons[0].residual_force_n.assign(3, 0.0);
  p.persons[0].tracking_error_m.assign(3, 0.0);
  p.interperson_force_n.assign(3, 0.0);
  p.persons[0].residual_force_ratio = 0.9;  // held up
  PlausibilityReport r = make_report("c.npz", scores(1, 3), p);
  EXPECT_FALSE(r.plausible);
  EXPECT_EQ(r.failed.at(0), "person 0: physics.residual_force_ratio 0.9 > 0.4");
  EXPECT_TRUE(report_json(r)["persons"][0]["physics"]["residual_force_ratio"].is_number());
  EXPECT_FALSE(report_json(r)["persons"][0]["physics"].contains("success"));
  p.assisted = false;
  p.persons[0].success = false;
  p.persons[0].survival_s = 0.5;
  r = make_report("c.npz", scores(1, 3), p);
  EXPECT_EQ(r.failed.at(0), "person 0: physics.success false (fell at 0.5 s)");
  EXPECT_EQ(report_json(r)["persons"][0]["physics"]["survival_s"], 0.5);
}

TEST(ReportTest, FramesCsvHasAHeaderAndARowPerFrame) {
  KinematicScore k = scores(2, 4);
  k.persons[1].frames[2].lowest_z_m = -0.03;
  const PlausibilityReport r = make_report("d.npz", k, std::nullopt);
  const auto path = test::scratch_dir() / "f.csv";
  write_frames_csv(r, path);
  std::istringstream in(test::slurp(path));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("frame,time_s,p0_lowest_z_mm,", 0), 0u);
  EXPECT_NE(line.find(",p1_retarget_error_mm,interperson_depth_mm"), std::string::npos);
  int rows = 0;
  while (std::getline(in, line)) {
    if (rows == 2) {
      EXPECT_NE(line.find(",-30,"), std::string::npos) << line;
    }
    ++rows;
  }
  EXPECT_EQ(rows, 4);
}

}  // namespace
}  // namespace umf
