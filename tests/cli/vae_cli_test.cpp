// `umf train vae` and `umf vae roundtrip` on a tiny corpus and a tiny config.
#include <gtest/gtest.h>

#include <fstream>

#include "cli_run.h"
#include "test_paths.h"
#include "umf/motion/scene_io.h"

namespace umf {
namespace {

using test::run_umf;
using test::RunResult;
namespace fs = std::filesystem;

const char* kTinyConfig = R"({"name": "tiny", "fps": 30, "max_frames": 48, "width": 32,
  "layers": 3, "heads": 2, "ff": 64, "dropout": 0.1, "latent_tokens": 4, "latent_dim": 8,
  "latent_adapter": true,
  "loss": {"kl": 1e-4, "position": 1, "trajectory": 100, "velocity": 30, "bone_length": 10, "foot_contact": 30},
  "train": {"batch": 8, "lr": 1e-3, "weight_decay": 0, "epochs": 2, "grad_clip": 1,
            "warmup_steps": 0, "crop_frames": 40, "noise_warmup_steps": 0, "seed": 1}})";

TEST(VaeCliTest, TrainsResumesAndRoundTrips) {
  const fs::path dir = test::scratch_dir();
  const std::string corpus = (dir / "corpus").string(), out = (dir / "run").string();
  ASSERT_EQ(run_umf("corpus build --out " + corpus + " --clips 8 --seed 2 --people 1-2 --quiet",
                    dir).exit_code,
            0);
  std::ofstream(dir / "tiny.json") << kTinyConfig;
  const std::string train = "train vae --data " + corpus + " --config " +
                            (dir / "tiny.json").string() + " --out " + out + " --quiet";

  RunResult r = run_umf(train + " --max-minutes 0.000001", dir);  // one epoch, then stop
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("epoch 1/2: loss"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stopped (resume with --resume) after 1 of 2 epochs"), std::string::npos);
  for (const char* f : {"vae.safetensors", "checkpoint.safetensors", "log.jsonl", "config.json"})
    EXPECT_TRUE(fs::exists(fs::path(out) / f)) << f;

  r = run_umf(train, dir);  // not without --resume
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("use --resume"), std::string::npos) << r.err;
  r = run_umf(train + " --resume", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("epoch 2/2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("finished after 2 of 2 epochs"), std::string::npos);
  r = run_umf(train + " --resume --epochs 3", dir);  // another schedule than the checkpoint's
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("resume with the same config"), std::string::npos) << r.err;

  // a scene at another frame rate comes back at its own rate and length
  const fs::path clip = *fs::directory_iterator(fs::path(corpus) / "motions");
  Scene scene = scene_read(clip);
  for (Motion& m : scene.people) m = motion_resample(m, 20.0);
  scene_write(dir / "at20.npz", scene);
  r = run_umf("vae roundtrip " + (dir / "at20.npz").string() + " --model " + out +
                  "/vae.safetensors --out " + (dir / "rec.npz").string(),
              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("reconstruction error"), std::string::npos) << r.out;
  const Scene rec = scene_read(dir / "rec.npz");
  EXPECT_EQ(rec.num_people(), scene.num_people());
  EXPECT_EQ(rec.num_frames(), scene.num_frames());
  EXPECT_EQ(rec.fps(), 20.0);
  EXPECT_TRUE(rec.extra_meta.contains("vae_roundtrip"));

  // --model also takes the model folder; a clamp far outside the training range changes
  // nothing for a corpus clip, a tight one changes the reconstruction
  const auto roundtrip = [&](const std::string& args) {
    const RunResult run = run_umf("vae roundtrip " + (dir / "at20.npz").string() + " " + args +
                                      " --out " + (dir / "rec2.npz").string(),
                                  dir);
    EXPECT_EQ(run.exit_code, 0) << args << " -> " << run.err;
    return scene_read(dir / "rec2.npz").people[0].p_W;
  };
  const std::vector<float> from_file = rec.people[0].p_W;
  EXPECT_EQ(roundtrip("--model " + out), from_file);
  EXPECT_EQ(roundtrip("--model " + out + " --input-limit 1000"), from_file);
  EXPECT_NE(roundtrip("--model " + out + " --input-limit 0.05"), from_file);
  EXPECT_EQ(scene_read(dir / "rec2.npz").extra_meta["vae_roundtrip"]["input_limit_std"], 0.05f);
}

TEST(VaeCliTest, BadInputIsAOneLineError) {
  const fs::path dir = test::scratch_dir();
  std::ofstream(dir / "bad.json") << R"({"name": "x"})";
  std::ofstream(dir / "scene.npz") << "not a zip";
  struct Case {
    std::string args, error;
  };
  const std::vector<Case> cases = {
      {"train vae --data " + dir.string() + " --config " + (dir / "bad.json").string() +
           " --out " + (dir / "o").string(),
       "bad.json: missing key 'fps'"},
      {"train vae --data " + dir.string() + " --out " + (dir / "o2").string(), dir.string()},
      {"vae roundtrip " + (dir / "scene.npz").string() + " --model " +
           (dir / "missing.safetensors").string() + " --out " + (dir / "r.npz").string(),
       "missing.safetensors"},
  };
  for (const Case& c : cases) {
    const RunResult r = run_umf(c.args, dir);
    EXPECT_EQ(r.exit_code, 1) << c.args;
    EXPECT_NE(r.err.find(c.error), std::string::npos) << c.args << " -> " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  // a negative clamp is a usage error (exit 2), naming the option
  const RunResult r = run_umf("vae roundtrip " + (dir / "scene.npz").string() +
                                  " --input-limit -1 --out " + (dir / "r.npz").string(),
                              dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--input-limit: Value -1 not in range"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "r.npz"));
}

// The bundled umf-small model is the default: a real clip (the HumanML3D fixture, 20 fps) comes
// back at its own rate and length, with the error printed and the model named in meta.json.
TEST(VaeCliTest, RoundTripUsesTheBundledModelByDefault) {
  UMF_REQUIRE_SHARED_DATA();
  const fs::path dir = test::scratch_dir();
  const std::string clip = (dir / "h3d.npz").string(), rec = (dir / "rec.npz").string();
  RunResult r = run_umf("import humanml3d " +
                            (test::shared_data_dir() / "humanml3d/000000_new_joints.npy").string() +
                            " --out " + clip,
                        dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_umf("vae roundtrip " + clip + " --out " + rec, dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("reconstruction error"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("umf-small (width 128, 3 layers"), std::string::npos) << r.out;
  const Scene in = scene_read(clip), out = scene_read(rec);
  EXPECT_EQ(out.num_frames(), in.num_frames());
  EXPECT_DOUBLE_EQ(out.people[0].fps, in.people[0].fps);
  EXPECT_NE(out.extra_meta.dump().find("umf-small/vae.safetensors"), std::string::npos);
}

}  // namespace
}  // namespace umf
