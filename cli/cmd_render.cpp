// `umf render SCENE.npz --out VIDEO.mp4 | --png STILL.png`: headless video and stills of a scene
// (sim/include/umf/sim/render.h). A scene written by `umf retarget` (qpos and the humanoids in
// meta.json) shows each person's MuJoCo humanoid in the scene file's arena; any other scene, or
// --skeleton, shows the joints as spheres and capsules. Each person's humanoid is rebuilt from
// their joints the way retarget_motion built it and must equal the stored MJCF (the qpos were
// solved on exactly that model); where it does not (a scene retargeted by another version), the
// scene is retargeted again here, with a warning (sim_input_from_scene). With --physics the
// humanoids are simulated tracking the motion (umf score's controller, sim/physics.h) and the
// simulated motion is drawn.

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>

#include "cli_util.h"
#include "commands.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"
#include "umf/motion/kinematics.h"
#include "umf/motion/scene_io.h"
#include "umf/retarget/hinges.h"
#include "umf/retarget/humanoid.h"
#include "umf/retarget/ik.h"
#include "umf/sim/physics.h"
#include "umf/sim/render.h"
#include "umf/sim/sim_input.h"

namespace umf::cli {
namespace {

namespace fs = std::filesystem;

struct RenderCommandOptions {
  std::string in;
  std::string out;         // video; "" for none
  std::string png;         // still; "" for none
  int64_t frame = 0;       // the still's frame
  int64_t max_frames = 0;  // render only the first frames; 0: all
  int width = 640, height = 480;
  std::string camera = "follow";
  std::string scene_file;  // "": the bundled scenes/flat.xml
  bool skeleton = false;
  double fps = 0.0;  // video frame rate; 0: the scene's
  int samples = 0;   // anti-aliasing samples per pixel
  bool no_shadows = false;
  bool quiet = false;
  bool physics = false;     // render the simulated (physics-tracked) motion
  bool unassisted = false;  // ... without the residual wrench
};

// The humanoids in the arena, or the bare arena for skeletons; owns what the clip points to.
struct LoadedClip {
  std::optional<SimScene> sim;
  MjModelPtr arena;
  RenderClip clip;
};

std::unique_ptr<LoadedClip> load_clip(const Scene& scene, const RenderCommandOptions& o,
                                      int64_t frames) {
  const fs::path scene_file =
      o.scene_file.empty() ? bundled_scene_path("flat.xml") : fs::path(o.scene_file);
  auto loaded = std::make_unique<LoadedClip>();
  const bool bodies = !o.skeleton && (scene_has_qpos(scene) || o.physics);
  if (bodies) {
    // the stored qpos when they fit the humanoids their joints give, else retargeted here
    SimInput in = sim_input_from_scene(scene, humanoid_templates(), o.in);
    for (const std::string& w : in.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    for (std::vector<double>& q : in.qpos) q.resize(frames * kHumanoidNq);
    loaded->sim = build_sim_scene(in.humanoids, scene_file);
    if (o.physics) {
      PhysicsOptions physics;
      physics.assisted = !o.unassisted;
      in.qpos = simulate_tracking(*loaded->sim, in.qpos, scene.fps(), physics, o.in).qpos;
    }
    loaded->clip = render_clip_bodies(*loaded->sim, std::move(in.qpos), scene.fps());
    return loaded;
  }
  loaded->arena = mj_load_xml_text(read_file_text(scene_file), scene_file.string());
  std::vector<Motion> people;
  for (const Motion& m : scene.people) people.push_back(motion_crop(m, 0, frames));
  loaded->clip = render_clip_skeletons(*loaded->arena, std::move(people));
  return loaded;
}

int run_render(const RenderCommandOptions& o) {
  if (o.out.empty() && o.png.empty()) {
    std::fprintf(stderr, "render: give --out VIDEO.mp4 and/or --png STILL.png\n");
    return kExitUsage;
  }
  const Scene scene = scene_read(o.in);
  const int64_t frames =
      o.max_frames > 0 ? std::min(o.max_frames, scene.num_frames()) : scene.num_frames();
  if (!o.png.empty() && o.frame >= frames)
    fail("--frame " + std::to_string(o.frame), "out of range (" + o.in + " has " +
                                                   std::to_string(frames) + " frames: 0 to " +
                                                   std::to_string(frames - 1) + ")");
  const std::unique_ptr<LoadedClip> loaded = load_clip(scene, o, frames);
  RenderOptions options;
  options.width = o.width;
  options.height = o.height;
  options.camera = render_camera_parse(o.camera);
  options.video_fps = o.fps;
  options.multisamples = o.samples;
  options.shadows = !o.no_shadows;
  const char* what = loaded->clip.qpos.empty() ? "skeletons" : "humanoids";
  if (!o.png.empty()) {
    make_parent_dirs(o.png);
    render_png(loaded->clip, options, o.frame, o.png);
    std::printf("wrote %s: frame %lld of %s, %s, %d x %d\n", o.png.c_str(),
                static_cast<long long>(o.frame), o.in.c_str(), what, o.width, o.height);
  }
  if (!o.out.empty()) {
    make_parent_dirs(o.out);
    ProgressBar bar("frames", 4, o.quiet);
    render_video(loaded->clip, options, o.out,
                 [&bar](int64_t done, int64_t total) { bar.update(done, total); });
    std::printf("wrote %s: %lld frames of %s, %s, %d x %d at %g fps\n", o.out.c_str(),
                static_cast<long long>(frames), o.in.c_str(), what, o.width, o.height,
                o.fps > 0.0 ? o.fps : scene.fps());
  }
  return kExitOk;
}

}  // namespace

void register_render(Registry& registry) {
  auto o = std::make_shared<RenderCommandOptions>();
  CLI::App* cmd = registry.add(registry.app(), "render",
                               "Render a scene headless to a video (ffmpeg) and/or a PNG still",
                               [o] { return run_render(*o); });
  cmd->add_option("scene", o->in, "Scene file (.npz); retargeted scenes show the humanoids")
      ->required();
  cmd->add_option("--out", o->out, "Video file to write (.mp4: H.264)");
  CLI::Option* png = cmd->add_option("--png", o->png, "PNG still to write (of --frame)");
  cmd->add_option("--frame", o->frame, "Frame of the still (default 0)")
      ->check(CLI::NonNegativeNumber)
      ->needs(png);
  cmd->add_option("--frames", o->max_frames, "Render only the first N frames")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--width", o->width, "Image width in pixels (default 640; even for video)")
      ->check(CLI::Range(kMinRenderSize, kMaxRenderSize));
  cmd->add_option("--height", o->height, "Image height in pixels (default 480; even for video)")
      ->check(CLI::Range(kMinRenderSize, kMaxRenderSize));
  cmd->add_option("--camera", o->camera,
                  "follow (default: a free camera following the persons) or fixed (the scene "
                  "file's camera 'overview')")
      ->check(CLI::IsMember({"follow", "fixed"}));
  cmd->add_option("--scene-file", o->scene_file,
                  "MuJoCo arena (default the bundled scenes/flat.xml)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--skeleton", o->skeleton, "Draw the joints even when the scene has humanoids");
  CLI::Option* physics = cmd->add_flag(
      "--physics", o->physics,
      "Render the physics simulation tracking the motion (retargets first when needed)");
  cmd->add_flag("--unassisted", o->unassisted,
                "With --physics: no residual force on the pelvis (the body may fall)")
      ->needs(physics);
  cmd->add_option("--fps", o->fps, "Video frame rate (default the scene's; nearest frames)")
      ->check(CLI::Range(1.0, 240.0));
  cmd->add_option("--samples", o->samples,
                  "Anti-aliasing samples per pixel (default 0; 2 or 4 look smoother and render "
                  "2-3x slower on the CPU)")
      ->check(CLI::Range(0, 16));
  cmd->add_flag("--no-shadows", o->no_shadows, "No shadows (about 2.5x faster on the CPU)");
  cmd->add_flag("--quiet", o->quiet, "No progress bar");
}

}  // namespace umf::cli
