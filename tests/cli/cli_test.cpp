// Tests for the `umf` binary: exit codes, one-line errors, and the bad-input table.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "python.h"
#include "cli_run.h"
#include "test_paths.h"
#include "umf/motion/npy.h"
#include "umf/motion/scene_io.h"

namespace umf {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

using test::RunResult;
using test::run_umf;
using test::slurp;

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

// A .npy file with the given header dict and raw data, padded as numpy does.
std::string npy_with_header(const std::string& dict, const std::string& data) {
  std::string header = dict;
  const size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  std::string bytes = "\x93NUMPY";
  bytes += '\x01';
  bytes += '\x00';
  bytes += static_cast<char>(header.size() & 0xff);
  bytes += static_cast<char>(header.size() >> 8);
  return bytes + header + data;
}

std::string floats(size_t count, float value = 0.5f) {
  std::string data(count * 4, '\0');
  for (size_t i = 0; i < count; ++i) std::memcpy(&data[i * 4], &value, 4);
  return data;
}

std::string joints_dict(const std::string& descr, const std::string& shape, bool fortran = false) {
  return "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") +
         ", 'shape': " + shape + ", }";
}

std::string tiny_bvh(const std::string& motion_block) {
  return "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition "
         "Zrotation Yrotation Xrotation\n  JOINT Spine\n  {\n    OFFSET 0 1 0\n    CHANNELS 3 "
         "Zrotation Yrotation Xrotation\n    End Site\n    {\n      OFFSET 0 1 0\n    }\n  }\n}\n" +
         motion_block;
}

std::string cmu_head(int lines) {
  std::ifstream in(test::kCmuBvh);
  std::string text, line;
  for (int i = 0; i < lines && std::getline(in, line); ++i) text += line + "\n";
  return text;
}

TEST(CliTest, VersionAndHelp) {
  const auto dir = test::scratch_dir();
  RunResult r = run_umf("--version", dir);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.out, HasSubstr("umf "));
  r = run_umf("help", dir);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.out, HasSubstr("import"));
  for (const char* sub : {"import bvh", "import humanml3d", "import interhuman", "info", "export bvh",
                          "export json", "bench"}) {
    r = run_umf(std::string(sub) + " --help", dir);
    EXPECT_EQ(r.exit_code, 0) << sub;
    EXPECT_THAT(r.out, HasSubstr("--")) << sub;
  }
}

TEST(CliTest, UsageErrorsExitWithTwo) {
  const auto dir = test::scratch_dir();
  EXPECT_EQ(run_umf("", dir).exit_code, 2);
  EXPECT_EQ(run_umf("frobnicate", dir).exit_code, 2);
  EXPECT_EQ(run_umf("import bvh " + test::kCmuBvh.string(), dir).exit_code, 2);  // no --out
  EXPECT_EQ(run_umf("import bvh x.bvh --fps -3 --out y.npz", dir).exit_code, 2);
  EXPECT_EQ(run_umf("info", dir).exit_code, 2);
}

TEST(CliTest, ImportsTheCmuClipAndPrintsItsSummary) {
  const auto dir = test::scratch_dir();
  const fs::path out = dir / "cmu.npz";
  RunResult r = run_umf("import bvh " + test::kCmuBvh.string() + " --out " + out.string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Scene scene = scene_read(out);
  EXPECT_EQ(scene.num_people(), 1);
  EXPECT_NEAR(static_cast<double>(scene.num_frames()), 688.0, 1.0);
  EXPECT_EQ(scene.fps(), 30.0);
  r = run_umf("info " + out.string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("people    1"));
  EXPECT_THAT(r.out, HasSubstr("at 30 fps"));
  EXPECT_THAT(r.out, HasSubstr("height"));
  r = run_umf("info --json " + out.string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["frames"], scene.num_frames());
  const double height = summary["persons"][0]["height_m"];
  EXPECT_GT(height, 1.3);
  EXPECT_LT(height, 1.9);
}

TEST(CliTest, NumpyOpensTheImportedScene) {
  UMF_REQUIRE_NUMPY();
  const auto dir = test::scratch_dir();
  const fs::path out = dir / "cmu.npz";
  ASSERT_EQ(run_umf("import bvh " + test::kCmuBvh.string() + " --out " + out.string(), dir).exit_code, 0);
  const std::string script =
      "import numpy as np, json, sys\n"
      "d = np.load(sys.argv[1])\n"
      "j = d['joints']\n"
      "assert j.dtype == np.float32 and j.ndim == 4 and j.shape[0] == 1 and j.shape[2:] == (22, 3), j.shape\n"
      "assert abs(j.shape[1] - 688) <= 1, j.shape\n"
      "assert float(d['fps']) == 30.0\n"
      "meta = json.loads(d['meta.json'])\n"
      "assert meta['joint_names'][15] == 'head' and meta['source']['kind'] == 'bvh', meta\n"
      "print('ok', j.shape)\n";
  EXPECT_EQ(test::run_python(dir, script, {out}), 0);
}

TEST(CliTest, ExportsBvhAndJsonThatReimport) {
  const auto dir = test::scratch_dir();
  const fs::path scene_path = dir / "cmu.npz";
  ASSERT_EQ(run_umf("import bvh " + test::kCmuBvh.string() + " --out " + scene_path.string(), dir).exit_code, 0);
  RunResult r = run_umf("export bvh " + scene_path.string() + " --out " + (dir / "cmu.bvh").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_umf("import bvh " + (dir / "cmu.bvh").string() + " --no-ground --out " + (dir / "again.npz").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Scene a = scene_read(scene_path), b = scene_read(dir / "again.npz");
  ASSERT_EQ(a.num_frames(), b.num_frames());
  double max_error = 0;
  for (size_t i = 0; i < a.people[0].p_W.size(); ++i)
    max_error = std::max(max_error, std::abs(static_cast<double>(a.people[0].p_W[i] - b.people[0].p_W[i])));
  EXPECT_LT(max_error, 1e-3);
  r = run_umf("export json " + scene_path.string() + " --out " + (dir / "cmu.json").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto json = nlohmann::json::parse(slurp(dir / "cmu.json"));
  EXPECT_EQ(json["num_frames"], a.num_frames());
  EXPECT_EQ(json["people"][0]["joints"].size(), static_cast<size_t>(a.num_frames()));
  EXPECT_NEAR(json["people"][0]["joints"][5][15][2].get<double>(), a.people[0].joint(5, 15).z(), 1e-5);
}

// A benchmark ends with one flat JSON object (this once crashed: the figures were iterated after
// the temporary holding them was gone).
TEST(CliTest, BenchPrintsOneJsonObjectLast) {
  const auto dir = test::scratch_dir();
  RunResult r = run_umf("bench features --repeats 1", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string last = r.out.substr(r.out.rfind('\n', r.out.size() - 2) + 1);
  const auto json = nlohmann::json::parse(last);
  EXPECT_EQ(json["benchmark"], "features");
  EXPECT_GT(json["features_frames_per_s"].get<double>(), 0.0);
  r = run_umf("bench", dir);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.out, HasSubstr("engine"));
  EXPECT_EQ(run_umf("bench no_such_bench", dir).exit_code, 1);
}

TEST(CliTest, CorpusAddThenStats) {
  UMF_REQUIRE_SHARED_DATA();
  const auto dir = test::scratch_dir();
  const auto h3d = test::shared_data_dir() / "humanml3d";
  RunResult r = run_umf("import humanml3d " + (h3d / "000000_new_joints.npy").string() + " --texts " +
                            (h3d / "000000_texts.txt").string() + " --out " + (dir / "kick.npz").string(),
                        dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_umf("corpus add " + (dir / "corpus").string() + " --from " + (dir / "kick.npz").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_umf("corpus stats --json " + (dir / "corpus").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto stats = nlohmann::json::parse(r.out);
  EXPECT_EQ(stats["clips"], 1);
  EXPECT_EQ(stats["captions"], 4);
  EXPECT_EQ(stats["clips_per_action"]["real:humanml3d"], 1);
  EXPECT_EQ(run_umf("corpus stats " + (dir / "nothing").string(), dir).exit_code, 1);
}

// The bad-input table: each case writes a malformed input, runs a command on it and expects exit
// code 1, exactly one line on stderr naming the input and the problem, and no output file.
struct BadInput {
  std::string name;
  std::string file;      // input file name written in the scratch folder ("" = none)
  std::string content;   // its bytes
  std::string command;   // with {in} and {out} placeholders
  std::string message;   // expected substring of the error
};

std::vector<BadInput> bad_inputs() {
  const std::string ok_dict = joints_dict("<f4", "(4, 22, 3)");
  const std::string nan = floats(1, std::nanf(""));
  const std::string bvh_frames = "MOTION\nFrames: 2\nFrame Time: 0.0333333\n0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0\n";
  return {
      {"missing_file", "", "", "import humanml3d {dir}/nope.npy --out {out}", "nope.npy"},
      {"npy_bad_magic", "j.npy", "NOTNUMPY" + std::string(120, ' '), "import humanml3d {in} --out {out}", "magic"},
      {"npy_truncated", "j.npy", npy_with_header(ok_dict, floats(4 * 66 - 10)), "import humanml3d {in} --out {out}", "truncated"},
      {"npy_fortran", "j.npy", npy_with_header(joints_dict("<f4", "(4, 22, 3)", true), floats(264)), "import humanml3d {in} --out {out}", "fortran"},
      {"npy_big_endian", "j.npy", npy_with_header(joints_dict(">f4", "(4, 22, 3)"), floats(264)), "import humanml3d {in} --out {out}", "big-endian"},
      {"npy_int_dtype", "j.npy", npy_with_header(joints_dict("<i4", "(4, 22, 3)"), floats(264)), "import humanml3d {in} --out {out}", "<i4"},
      {"npy_nan", "j.npy", npy_with_header(ok_dict, floats(263) + nan), "import humanml3d {in} --out {out}", "non-finite"},
      {"npy_wrong_shape", "j.npy", npy_with_header(joints_dict("<f4", "(4, 21, 3)"), floats(252)), "import humanml3d {in} --out {out}", "(T, 22, 3)"},
      {"npy_zero_frames", "j.npy", npy_with_header(joints_dict("<f4", "(0, 22, 3)"), ""), "import humanml3d {in} --out {out}", "zero frames"},
      {"interhuman_columns", "p.npy", npy_with_header(joints_dict("<f4", "(4, 66)"), floats(264)), "import interhuman {in} --out {out}", "(T, 492)"},
      {"captions_malformed", "t.txt", "a person walks\n", "import humanml3d {shared}/humanml3d/000000_new_joints.npy --texts {in} --out {out}", "line 1"},
      {"npz_not_a_zip", "s.npz", "this is not a zip archive at all, just text\n", "info {in}", "zip"},
      {"npz_truncated", "s.npz", "", "info {in}", "s.npz"},  // filled in by the test from a real file
      {"bvh_empty", "m.bvh", "", "import bvh {in} --out {out}", "m.bvh"},
      {"bvh_no_hierarchy", "m.bvh", "ROOT Hips\n{\n}\n", "import bvh {in} --out {out}", "HIERARCHY"},
      {"bvh_truncated_motion", "m.bvh", tiny_bvh("MOTION\nFrames: 3\nFrame Time: 0.0333333\n0 0 0 0 0 0 0 0 0\n"), "import bvh {in} --out {out}", "m.bvh"},
      {"bvh_missing_channels", "m.bvh", tiny_bvh("MOTION\nFrames: 1\nFrame Time: 0.0333333\n0 0 0 0 0 0\n"), "import bvh {in} --out {out}", "m.bvh"},
      {"bvh_nan", "m.bvh", tiny_bvh("MOTION\nFrames: 1\nFrame Time: 0.0333333\n0 0 0 0 0 nan 0 0 0\n"), "import bvh {in} --out {out}", "m.bvh"},
      {"bvh_zero_frames", "m.bvh", tiny_bvh("MOTION\nFrames: 0\nFrame Time: 0.0333333\n"), "import bvh {in} --out {out}", "frames"},
      {"bvh_unknown_joints", "m.bvh", tiny_bvh(bvh_frames), "import bvh {in} --out {out}", "m.bvh"},
      {"bvh_cmu_truncated", "m.bvh", cmu_head(200), "import bvh {in} --out {out}", "m.bvh"},
  };
}

TEST(CliTest, BadInputTable) {
  const auto dir = test::scratch_dir();
  const auto shared = test::shared_data_dir();
  ASSERT_GE(bad_inputs().size(), 15u);
  for (BadInput c : bad_inputs()) {
    SCOPED_TRACE(c.name);
    if (c.command.find("{shared}") != std::string::npos && shared.empty()) continue;
    const fs::path case_dir = dir / c.name;
    fs::create_directories(case_dir);
    const fs::path in = case_dir / (c.file.empty() ? "none" : c.file);
    const fs::path out = case_dir / "out.npz";
    if (c.name == "npz_truncated") {
      ASSERT_EQ(run_umf("import bvh " + test::kCmuBvh.string() + " --out " + (case_dir / "full.npz").string(), case_dir).exit_code, 0);
      const std::string full = slurp(case_dir / "full.npz");
      c.content = full.substr(0, full.size() / 2);
    }
    if (!c.file.empty()) write_bytes(in, c.content);
    auto replace = [](std::string s, const std::string& key, const std::string& value) {
      for (size_t at; (at = s.find(key)) != std::string::npos;) s.replace(at, key.size(), value);
      return s;
    };
    std::string args = replace(c.command, "{in}", in.string());
    args = replace(args, "{out}", out.string());
    args = replace(args, "{dir}", case_dir.string());
    args = replace(args, "{shared}", shared.string());
    const RunResult r = run_umf(args, case_dir);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_THAT(r.err, HasSubstr(c.message));
    const std::string named = c.file.empty() ? "nope.npy" : (c.command.find("{in}") != std::string::npos ? c.file : "");
    if (!named.empty()) {
      EXPECT_THAT(r.err, HasSubstr(named));
    }
    EXPECT_FALSE(fs::exists(out));
    for (const auto& entry : fs::directory_iterator(case_dir))
      EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }
}

}  // namespace
}  // namespace umf
