// `umf train all | pflow | sflow` and `umf generate` on a tiny corpus with tiny configs, and their
// errors.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_run.h"
#include "test_paths.h"
#include "umf/motion/io.h"
#include "umf/motion/scene_io.h"

namespace umf {
namespace {

using test::run_umf;
using test::RunResult;
namespace fs = std::filesystem;

const char* kTinyVae = R"({"name": "tiny", "fps": 30, "max_frames": 40, "width": 32,
  "layers": 1, "heads": 2, "ff": 64, "dropout": 0, "latent_tokens": 16, "latent_dim": 4,
  "latent_adapter": true,
  "loss": {"kl": 1e-4, "position": 30, "trajectory": 100, "velocity": 30, "bone_length": 10, "foot_contact": 30},
  "train": {"batch": 8, "lr": 1e-3, "weight_decay": 0, "epochs": 2, "grad_clip": 1,
            "warmup_steps": 0, "crop_frames": 40, "noise_warmup_steps": 0, "seed": 1}})";

const char* kTinyFlows = R"({"name": "tiny", "stages": 2,
  "prior_text": {"width": 16, "layers": 1, "heads": 2, "ff": 32, "dropout": 0.1, "max_words": 16},
  "response_text": {"width": 16, "layers": 1, "heads": 2, "ff": 32, "dropout": 0.1, "max_words": 16},
  "prior": {"width": 16, "layers": 3, "heads": 2, "ff": 32, "dropout": 0.1},
  "response": {"width": 16, "layers": 3, "heads": 2, "ff": 32, "dropout": 0.1},
  "adapter": {"width": 16, "layers": 1, "heads": 2, "ff": 32, "dropout": 0.1},
  "lambda_recon": 1, "max_people": 4,
  "train": {"batch": 16, "lr": 1e-3, "weight_decay": 0, "epochs": 2, "grad_clip": 1,
            "warmup_steps": 0, "text_drop": 0.1, "seed": 1},
  "sampling": {"prior_steps": 50, "response_steps": 10, "solver": "euler", "cfg": 3}})";

struct TinyModel {
  fs::path dir, model;
};

// A corpus of 10 clips (1 or 2 people) and a model trained on it by `umf train all` in two
// chunks (stopped after the VAE's first epoch, then resumed).
const TinyModel& tiny_model() {
  static const TinyModel m = [] {
    TinyModel t;
    t.dir = test::scratch_dir();
    t.model = t.dir / "model";
    const fs::path corpus = t.dir / "corpus", configs = t.dir / "tiny";
    EXPECT_EQ(run_umf("corpus build --out " + corpus.string() +
                          " --clips 10 --seed 3 --people 1-2 --quiet",
                      t.dir)
                  .exit_code,
              0);
    fs::create_directories(configs);
    std::ofstream(configs / "vae.json") << kTinyVae;
    std::ofstream(configs / "flows.json") << kTinyFlows;
    const std::string train = "train all --data " + corpus.string() + " --config " +
                              configs.string() + " --out " + t.model.string() + " --quiet";
    RunResult r = run_umf(train + " --max-minutes 0.000001", t.dir);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("vae epoch 1/2"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("stopped: run again with --resume"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(t.model / "flows.safetensors"));
    r = run_umf(train + " --resume", t.dir);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("vae epoch 2/2"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("pflow epoch 2/2"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("sflow epoch 2/2"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("model folder: " + t.model.string()), std::string::npos) << r.out;
    return t;
  }();
  return m;
}

TEST(FlowCliTest, TrainAllMakesAModelFolderThatGenerates) {
  const TinyModel& m = tiny_model();
  for (const char* f : {"vae.safetensors", "flows.safetensors", "vae/log.jsonl",
                        "pflow/log.jsonl", "sflow/log.jsonl", "sflow/checkpoint.safetensors"})
    EXPECT_TRUE(fs::exists(m.model / f)) << f;
  const std::string gen = "generate --model " + m.model.string() +
                          " --text \"someone waves\" --people 3 --seed 4 --out ";
  RunResult r = run_umf(gen + (m.dir / "a.npz").string(), m.dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("generated 3 person(s), 41 frames at 30 fps"), std::string::npos) << r.out;
  // two further persons, 10 S-Flow steps per draw, 1 to 8 draws each (--response-candidates)
  const std::string counts = "(seed 4, 50 P-Flow + ";
  const size_t at = r.out.find(counts);
  ASSERT_NE(at, std::string::npos) << r.out;
  const int response_evaluations = std::stoi(r.out.substr(at + counts.size()));
  EXPECT_EQ(response_evaluations % 10, 0) << r.out;
  EXPECT_GE(response_evaluations, 20) << r.out;
  EXPECT_LE(response_evaluations, 160) << r.out;
  const Scene a = scene_read(m.dir / "a.npz");
  EXPECT_EQ(a.num_people(), 3);
  EXPECT_EQ(a.texts, std::vector<std::string>{"someone waves"});
  EXPECT_EQ(a.seed, 4u);
  EXPECT_EQ(a.extra_meta["generate"]["prior_steps"], 50);
  EXPECT_EQ(a.extra_meta["generate"]["solver"], "euler");
  EXPECT_EQ(a.extra_meta["generate"]["foot_lock"], true);
  EXPECT_EQ(a.extra_meta["generate"]["ground"], true);
  EXPECT_EQ(a.source["kind"], "generated");
  // --no-foot-lock: the raw decoding. The clean-up puts each person on one rigid skeleton (every
  // bone one length over the motion), keeps the pelvis' path over the floor and puts nothing
  // under the floor
  r = run_umf(gen + (m.dir / "raw.npz").string() + " --no-foot-lock", m.dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Scene raw = scene_read(m.dir / "raw.npz");
  EXPECT_EQ(raw.extra_meta["generate"]["foot_lock"], false);
  EXPECT_EQ(raw.extra_meta["generate"]["ground"], true);
  for (const Motion& person : raw.people) EXPECT_NEAR(motion_lowest_z(person), 0.035f, 1e-6);
  ASSERT_EQ(raw.num_frames(), a.num_frames());
  for (int n = 0; n < 3; ++n) {
    const Motion &clean = a.people[n], &decoded = raw.people[n];
    for (int64_t t = 0; t < clean.num_frames(); ++t) {
      const Eigen::Vector3f d = clean.joint(t, kPelvis) - decoded.joint(t, kPelvis);
      EXPECT_NEAR(d.head<2>().norm(), 0.f, 1e-5) << n << " " << t;
    }
    EXPECT_GE(motion_lowest_z(clean), 0.035f - 1e-5f);  // nothing under the floor
    for (int j = 1; j < kNumJoints; ++j) {
      float lo = 1e9f, hi = -1e9f;
      for (int64_t t = 0; t < clean.num_frames(); ++t) {
        const float len = (clean.joint(t, j) - clean.joint(t, kParents[j])).norm();
        lo = std::min(lo, len);
        hi = std::max(hi, len);
      }
      EXPECT_LT(hi - lo, 1e-4f) << "person " << n << " bone " << j;
    }
  }
  // deterministic: the same command gives the same bytes
  r = run_umf(gen + (m.dir / "b.npz").string(), m.dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_file_bytes(m.dir / "a.npz"), read_file_bytes(m.dir / "b.npz"));
  // another budget and solver
  r = run_umf("generate --model " + m.model.string() +
                  " --text walks --people 1 --seconds 1 --prior-steps 6 --response-steps 2 "
                  "--solver rk4 --cfg 1 --response-cfg 2 --stage-ratio 5 --out " +
                  (m.dir / "c.npz").string(),
              m.dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Scene c = scene_read(m.dir / "c.npz");
  EXPECT_EQ(c.num_frames(), 31);
  EXPECT_EQ(c.extra_meta["generate"]["stage_ratio"], 5.0);
  EXPECT_EQ(a.extra_meta["generate"]["stage_ratio"], 4.0);
  EXPECT_EQ(c.extra_meta["generate"]["cfg"], 1.0);
  EXPECT_EQ(c.extra_meta["generate"]["response_cfg"], 2.0);
  EXPECT_EQ(a.extra_meta["generate"]["cfg"], 3.0);
  EXPECT_EQ(a.extra_meta["generate"]["response_cfg"], 1.0);  // the default
  EXPECT_EQ(a.extra_meta["generate"]["response_candidates"], 8);  // the default
}

// `umf eval responses`: S-Flow against the corpus' own responders, figures on stdout and as JSON.
TEST(FlowCliTest, EvalResponsesReportsThePlacementOnKnownData) {
  const TinyModel& m = tiny_model();
  const fs::path json = m.dir / "eval" / "responses.json";
  const std::string eval = "eval responses --data " + (m.dir / "corpus").string() +
                           " --split train --model " + m.model.string() +
                           " --response-steps 2 --seeds 1,2";
  RunResult r = run_umf(eval + " --json " + json.string(), m.dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("closest approach to a person before it: data"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2 seed(s), S-Flow 2 euler steps at guidance 1"), std::string::npos)
      << r.out;
  std::ifstream in(json);
  const nlohmann::json f = nlohmann::json::parse(in);
  EXPECT_GT(f["windows"].get<int>(), 0);
  EXPECT_EQ(f["responders"].get<int>() % 2, 0);  // every responder once per seed
  EXPECT_GT(f["closest_data_m"].get<double>(), 0.0);
  EXPECT_GE(f["overlap_model"].get<double>(), 0.0);
  EXPECT_LE(f["overlap_model"].get<double>(), 1.0);
  // bad seeds: one line, nothing written
  const fs::path bad = m.dir / "eval" / "bad.json";
  r = run_umf(eval + ",x --json " + bad.string(), m.dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--seeds '1,2,x': expected comma-separated non-negative integers"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(bad));
}

TEST(FlowCliTest, BadInputIsAOneLineErrorAndWritesNothing) {
  const TinyModel& m = tiny_model();
  const std::string model = " --model " + m.model.string();
  const std::string out = " --out " + (m.dir / "bad.npz").string();
  struct Case {
    std::string args, error;
  };
  const std::vector<Case> cases = {
      {"generate --text hi --people 5" + model + out, "--people 5: this model makes 1 to 4 people"},
      {"generate --text hi --seconds 60" + model + out, "--seconds 60.00: this model makes"},
      {"generate --text hi --solver heun" + model + out, "heun"},
      {"generate --text hi --model " + (m.dir / "nowhere").string() + out, "nowhere"},
      {"train pflow --data " + (m.dir / "corpus").string() + " --vae " +
           (m.model / "flows.safetensors").string() + " --out " + (m.dir / "p").string(),
       "expected umf.vae"},
      {"train sflow --data " + (m.dir / "corpus").string() + " --vae " +
           (m.model / "vae.safetensors").string() + " --flows " +
           (m.model / "vae.safetensors").string() + " --out " + (m.dir / "s").string(),
       "expected umf.flows"},
  };
  for (const Case& c : cases) {
    const RunResult r = run_umf(c.args, m.dir);
    EXPECT_EQ(r.exit_code, 1) << c.args;
    EXPECT_NE(r.err.find(c.error), std::string::npos) << c.args << " -> " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_FALSE(fs::exists(m.dir / "bad.npz"));
  EXPECT_EQ(run_umf("generate --text hi --people 0" + model + out, m.dir).exit_code, 2);
  EXPECT_EQ(run_umf("generate --text hi --stage-ratio 0.5" + model + out, m.dir).exit_code, 2);
  EXPECT_EQ(run_umf("generate --text hi --response-cfg -1" + model + out, m.dir).exit_code, 2);
  EXPECT_EQ(run_umf("generate --text hi --response-candidates 0" + model + out, m.dir).exit_code,
            2);
}

}  // namespace
}  // namespace umf
