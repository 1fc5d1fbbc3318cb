// `umf bench sim`: the simulator's three speeds, on one core, with the CMU 01_01 clip (30 fps)
// retargeted once and copied to N persons standing 1 m apart (person i shifted by i m along Y):
//   kinematic: score_kinematic of the whole clip (mj_kinematics + mj_collision per frame and every
//              metric), person-frames per second; target >= 50,000;
//   physics:   simulate_tracking (assisted) of the first 4 s, real-time factor = simulated seconds
//              / wall seconds of the steps; targets >= 20 (N = 1), >= 8 (N = 2), >= 2 (N = 8); also
//              N = 8 with every person's self-collisions on, what the collision bits save;
//   render:    render_frames_per_s at 640 x 480 (shadows, no multisampling), N = 1 and 2;
//              target >= 15 frames/s.
// Each figure is the best of `repeats` runs (the machine's noise only ever slows a run).
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>

#include "umf/bench/bench.h"
#include "umf/motion/error.h"
#include "umf/motion/importers.h"
#include "umf/retarget/hinges.h"
#include "umf/retarget/ik.h"
#include "umf/sim/kinematic.h"
#include "umf/sim/physics.h"
#include "umf/sim/render.h"

namespace umf::bench {
namespace {

namespace fs = std::filesystem;

fs::path models_dir() {
  if (const char* dir = std::getenv("UMF_MODELS_DIR")) return fs::path(dir);
  return fs::path(UMF_BENCH_MODELS_DIR);
}

fs::path flat_scene() { return models_dir().parent_path() / "scenes" / "flat.xml"; }

struct Crowd {
  SimScene scene;
  std::vector<std::vector<double>> qpos;
  Scene reference;
};

// N copies of one retargeted clip, person i 1 m further along Y (frames [0, frames)).
Crowd crowd(const Motion& motion, const RetargetResult& r, int N, int64_t frames,
            bool self_collision) {
  Crowd c;
  std::vector<Humanoid> humanoids;
  for (int i = 0; i < N; ++i) {
    Motion m = motion_crop(motion, 0, frames);
    for (int64_t t = 0; t < frames; ++t)
      for (int j = 0; j < kNumJoints; ++j) m.joint(t, j).y() += static_cast<float>(i);
    std::string prefix = "p";
    prefix += std::to_string(i);
    prefix += '_';
    humanoids.push_back(retarget_humanoid(m, prefix, models_dir() / "humanoid", "bench"));
    std::vector<double> q(r.qpos.begin(), r.qpos.begin() + frames * kHumanoidNq);
    for (int64_t t = 0; t < frames; ++t) q[t * kHumanoidNq + 1] += i;
    c.qpos.push_back(std::move(q));
    c.reference.people.push_back(std::move(m));
  }
  SimSceneOptions o;
  o.self_collision = self_collision;
  c.scene = build_sim_scene(humanoids, flat_scene(), o);
  return c;
}

template <typename F>
double best_seconds(int repeats, F&& run) {
  double best = 1e300;
  for (int k = 0; k < std::max(1, repeats); ++k) {
    const auto start = std::chrono::steady_clock::now();
    run();
    best = std::min(
        best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return best;
}

nlohmann::json bench_sim(const BenchOptions& options, std::ostream& log) {
  const fs::path clip = "/usr/share/assimp/models/BVH/01_01.bvh";
  if (!fs::exists(clip))
    fail(clip.string(), "benchmark input not found (install assimp-testmodels)");
  const Motion motion = import_bvh(clip, BvhImportOptions{}).people.at(0);
  const RetargetResult r = retarget_motion(motion, {}, models_dir() / "humanoid", clip.string());
  const int64_t T = r.num_frames;
  nlohmann::json out = {{"clip", clip.string()}, {"frames", T}};

  nlohmann::json kin = nlohmann::json::object();
  for (int N : {1, 2, 8}) {
    const Crowd c = crowd(motion, r, N, T, false);
    const double s = best_seconds(
        options.repeats, [&] { score_kinematic(c.scene, c.qpos, motion.fps, &c.reference); });
    kin[std::to_string(N)] = N * T / s;
    log << "kinematic, " << N << " person(s): " << N * T / s << " person-frames/s\n";
  }
  out["kinematic_person_frames_per_s"] = kin;
  out["kinematic_target"] = 50000;

  const int64_t physics_frames = std::min<int64_t>(T, 121);  // 4 s at 30 fps
  const double sim_s = (physics_frames - 1) / motion.fps;
  nlohmann::json rtf = nlohmann::json::object();
  auto physics_rtf = [&](int N, bool self_collision) {
    const Crowd c = crowd(motion, r, N, physics_frames, self_collision);
    double best = 0.0;
    for (int k = 0; k < std::max(1, options.repeats); ++k)
      best = std::max(best, sim_s / simulate_tracking(c.scene, c.qpos, motion.fps).wall_s);
    log << "physics, " << N << " person(s)" << (self_collision ? " with self-collisions" : "")
        << ": real-time factor " << best << "\n";
    return best;
  };
  for (int N : {1, 2, 8}) rtf[std::to_string(N)] = physics_rtf(N, false);
  out["physics_rtf"] = rtf;
  out["physics_rtf_8_self_collision"] = physics_rtf(8, true);
  out["physics_rtf_targets"] = {{"1", 20}, {"2", 8}, {"8", 2}};

  nlohmann::json fps = nlohmann::json::object();
  for (int N : {1, 2}) {
    const Crowd c = crowd(motion, r, N, std::min<int64_t>(T, 60), false);
    const RenderClip render_clip = render_clip_bodies(c.scene, c.qpos, motion.fps);
    double best = 0.0;
    for (int k = 0; k < std::max(1, options.repeats); ++k)
      best = std::max(best, render_frames_per_s(render_clip, RenderOptions{}, 30));
    fps[std::to_string(N)] = best;
    log << "render 640x480, " << N << " person(s): " << best << " frames/s\n";
  }
  out["render_frames_per_s"] = fps;
  out["render_target"] = 15;
  return out;
}

}  // namespace

const Benchmark& sim_benchmark() {
  static const Benchmark b{"sim",
                           "kinematic scoring (person-frames/s), physics tracking (real-time "
                           "factor) and 640x480 rendering (frames/s) of the CMU clip, one core",
                           bench_sim};
  return b;
}

}  // namespace umf::bench
