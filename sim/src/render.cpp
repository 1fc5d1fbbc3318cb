// Headless rendering (render.h): clips, the Renderer (EGL + MuJoCo's offscreen renderer), the
// follow camera, PNG stills, videos through ffmpeg and the benchmark hook.
#include "umf/sim/render.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "egl_context.h"
#include "ffmpeg_pipe.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"
#include "umf/retarget/hinges.h"

namespace umf {
namespace {

const char* kWhere = "render";

// One colour per person (cycled): the humanoid's torso material, the skeleton's bones.
// (orange first: the ground's checker is blue)
constexpr std::array<std::array<float, 4>, 6> kPersonRgba = {{{0.95f, 0.55f, 0.20f, 1.f},
                                                              {0.35f, 0.75f, 0.35f, 1.f},
                                                              {0.90f, 0.25f, 0.30f, 1.f},
                                                              {0.95f, 0.85f, 0.30f, 1.f},
                                                              {0.65f, 0.45f, 0.85f, 1.f},
                                                              {0.25f, 0.80f, 0.80f, 1.f}}};

constexpr int kShadowMapSize = 2048;  // pixels, largest shadow map (scenes may ask for less)

constexpr double kJointRadius_m = 0.035;  // skeleton spheres
constexpr double kHeadRadius_m = 0.09;
constexpr double kBoneRadius_m = 0.022;  // skeleton capsules

// Follow camera: smoothing window, closest distance (a standing person fills about 80 % of the
// height at 45 degrees fovy) and the margin kept around the persons' spread.
constexpr double kFollowWindow_s = 1.0;
constexpr double kFollowMinDistance_m = 3.5;
constexpr double kFollowMargin_m = 0.8;

std::string person_prefix(int i) {  // "p<i>_" (appending: GCC 12 warns falsely on "p" + ...)
  std::string p = "p";
  p += std::to_string(i);
  p += '_';
  return p;
}

// Throws MuJoCo's fatal errors (mju_error) as umf::Error while alive; MuJoCo's default handler
// exits the process. The previous handler is restored afterwards.
class MujocoErrorGuard {
 public:
  MujocoErrorGuard() : previous_(mju_user_error) { mju_user_error = &throw_error; }
  ~MujocoErrorGuard() { mju_user_error = previous_; }
  MujocoErrorGuard(const MujocoErrorGuard&) = delete;
  MujocoErrorGuard& operator=(const MujocoErrorGuard&) = delete;

 private:
  static void throw_error(const char* message) {
    throw Error(std::string(kWhere) + ": MuJoCo: " + message);
  }
  void (*previous_)(const char*);
};

bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

// Pelvis position of person i at frame t.
Eigen::Vector3d pelvis_W(const RenderClip& clip, int i, int64_t t) {
  if (!clip.qpos.empty()) return Eigen::Map<const Eigen::Vector3d>(&clip.qpos[i][t * kHumanoidNq]);
  return clip.skeletons[i].joint_d(t, kPelvis);
}

// Moving average of each column over a centred window of 2 half + 1 frames (clipped at the ends).
std::vector<Eigen::Vector4d> moving_average(const std::vector<Eigen::Vector4d>& x, int64_t half) {
  const int64_t T = static_cast<int64_t>(x.size());
  std::vector<Eigen::Vector4d> prefix(T + 1, Eigen::Vector4d::Zero());
  for (int64_t t = 0; t < T; ++t) prefix[t + 1] = prefix[t] + x[t];
  std::vector<Eigen::Vector4d> out(T);
  for (int64_t t = 0; t < T; ++t) {
    const int64_t a = std::max<int64_t>(0, t - half), b = std::min(T, t + half + 1);
    out[t] = (prefix[b] - prefix[a]) / static_cast<double>(b - a);
  }
  return out;
}

// Per frame: (lookat x, y, z, distance) of the follow camera: the persons' mean pelvis and a
// distance that keeps their spread (largest horizontal pelvis distance from the mean) plus a
// margin in view, both smoothed over kFollowWindow_s.
std::vector<Eigen::Vector4d> follow_camera_track(const RenderClip& clip, const mjModel& m,
                                                 double aspect) {
  const int N = clip.num_persons();
  const int64_t T = clip.num_frames();
  const double tan_half_fovy = std::tan(0.5 * m.vis.global.fovy * M_PI / 180.0);
  std::vector<Eigen::Vector4d> raw(T);
  for (int64_t t = 0; t < T; ++t) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int i = 0; i < N; ++i) mean += pelvis_W(clip, i, t) / N;
    double spread_m = 0.0;
    for (int i = 0; i < N; ++i)
      spread_m = std::max(spread_m, (pelvis_W(clip, i, t) - mean).head<2>().norm());
    const double fit_m = (spread_m + kFollowMargin_m) / (tan_half_fovy * std::min(1.0, aspect));
    raw[t] = Eigen::Vector4d(mean.x(), mean.y(), mean.z(), std::max(kFollowMinDistance_m, fit_m));
  }
  const auto half = static_cast<int64_t>(std::lround(0.5 * kFollowWindow_s * clip.fps));
  return moving_average(raw, half);
}

}  // namespace

RenderCamera render_camera_parse(const std::string& name) {
  if (name == "follow") return RenderCamera::kFollow;
  if (name == "fixed") return RenderCamera::kFixed;
  throw Error("--camera '" + name + "': expected follow or fixed");
}

int RenderClip::num_persons() const {
  return static_cast<int>(qpos.empty() ? skeletons.size() : qpos.size());
}

int64_t RenderClip::num_frames() const {
  if (!qpos.empty()) return static_cast<int64_t>(qpos[0].size()) / kHumanoidNq;
  return skeletons.empty() ? 0 : skeletons[0].num_frames();
}

RenderClip render_clip_bodies(const SimScene& scene, std::vector<std::vector<double>> qpos,
                              double fps) {
  const size_t N = scene.persons.size();
  if (qpos.size() != N || N == 0)
    fail(kWhere,
         std::to_string(qpos.size()) + " qpos trajectories for " + std::to_string(N) + " persons");
  if (!(fps > 0.0 && fps <= kMaxFps))
    fail(kWhere, "fps " + std::to_string(fps) + " (0 < fps <= 1000)");
  for (size_t i = 0; i < N; ++i) {
    const std::string who = "person " + std::to_string(i) + ": ";
    if (qpos[i].empty() || qpos[i].size() % kHumanoidNq != 0)
      fail(kWhere, who + "qpos of " + std::to_string(qpos[i].size()) +
                       " values, expected T * 70 with T >= 1");
    if (qpos[i].size() != qpos[0].size())
      fail(kWhere, who + std::to_string(qpos[i].size() / kHumanoidNq) + " frames, person 0 has " +
                       std::to_string(qpos[0].size() / kHumanoidNq));
    if (!all_finite(qpos[i])) fail(kWhere, who + "non-finite qpos");
  }
  RenderClip clip;
  clip.model = scene.model.get();
  clip.fps = fps;
  for (const SimPerson& p : scene.persons) clip.qpos_adr.push_back(p.qpos_adr);
  clip.qpos = std::move(qpos);
  return clip;
}

RenderClip render_clip_skeletons(const mjModel& arena, std::vector<Motion> people) {
  if (people.empty()) fail(kWhere, "no persons");
  for (size_t i = 0; i < people.size(); ++i) {
    const std::string who = "person " + std::to_string(i);
    motion_validate(people[i], std::string(kWhere) + ": " + who);
    if (people[i].num_frames() != people[0].num_frames() || people[i].fps != people[0].fps)
      fail(kWhere, who + ": frames or fps differ from person 0's");
  }
  RenderClip clip;
  clip.model = &arena;
  clip.fps = people[0].fps;
  clip.skeletons = std::move(people);
  return clip;
}

// ---- Renderer ----

struct Renderer::State {
  EglContext egl;  // first: destroyed last, after MuJoCo's GL objects
  const RenderClip* clip = nullptr;
  int width = 0, height = 0;
  MjModelPtr model;  // copy of clip->model: offscreen size, person colours
  MjDataPtr data;
  mjvOption option;
  mjvCamera camera;
  mjvScene scene;
  mjrContext context;
  std::vector<Eigen::Vector4d> follow;    // (T) lookat xyz, distance (follow camera)
  std::vector<uint8_t> bottom_up, image;  // (H, W, 3) as read back / rows top-down

  // Defaults first, so that the destructor may free them whatever the constructor reached.
  State() {
    mjv_defaultOption(&option);
    mjv_defaultCamera(&camera);
    mjv_defaultScene(&scene);
    mjr_defaultContext(&context);
  }
  ~State() {
    mjv_freeScene(&scene);  // plain memory
    try {
      egl.make_current();  // MuJoCo frees its GL objects in the current context
    } catch (const Error&) {
      return;  // not current: the GL objects go with the context
    }
    mjr_freeContext(&context);
  }
};

namespace {

void check_size(const RenderOptions& o) {
  if (o.multisamples < 0 || o.multisamples > 16)
    throw Error("render: " + std::to_string(o.multisamples) + " multisamples (0 to 16)");
  for (const auto& [name, v] : {std::pair{"--width", o.width}, std::pair{"--height", o.height}})
    if (v < kMinRenderSize || v > kMaxRenderSize)
      throw Error(std::string(name) + " " + std::to_string(v) + ": expected " +
                  std::to_string(kMinRenderSize) + " to " + std::to_string(kMaxRenderSize) +
                  " pixels");
}

// Person i's torso in its colour, so that persons can be told apart.
void colour_persons(mjModel& m, int num_persons) {
  for (int i = 0; i < num_persons; ++i) {
    const int mat = mj_id(m, mjOBJ_MATERIAL, person_prefix(i) + "torso");
    if (mat >= 0) std::copy_n(kPersonRgba[i % kPersonRgba.size()].data(), 4, m.mat_rgba + 4 * mat);
  }
}

void check_options(const RenderClip& clip, const RenderOptions& o) {
  check_size(o);
  if (clip.model == nullptr || clip.num_frames() < 1) fail(kWhere, "empty clip");
  if (o.camera == RenderCamera::kFixed && mj_id(*clip.model, mjOBJ_CAMERA, o.fixed_camera) < 0)
    fail(kWhere, "the scene file has no camera '" + o.fixed_camera + "' (--camera fixed)");
}

void setup_camera(Renderer::State& s, const RenderOptions& o) {
  if (o.camera == RenderCamera::kFixed) {
    s.camera.type = mjCAMERA_FIXED;
    s.camera.fixedcamid = mj_id(*s.model, mjOBJ_CAMERA, o.fixed_camera);
    return;
  }
  s.camera.type = mjCAMERA_FREE;
  s.camera.azimuth = s.model->vis.global.azimuth;
  s.camera.elevation = s.model->vis.global.elevation;
  s.follow = follow_camera_track(*s.clip, *s.model, double(o.width) / o.height);
}

void make_gl_context(Renderer::State& s) {
  const int N = s.clip->num_persons();
  MujocoErrorGuard guard;
  mjv_makeScene(s.model.get(), &s.scene,
                s.model->ngeom + s.model->nsite + 2 * kNumJoints * N + 100);
  mjr_makeContext(s.model.get(), &s.context, mjFONTSCALE_50);
  mjr_setBuffer(mjFB_OFFSCREEN, &s.context);
  if (s.context.currentBuffer != mjFB_OFFSCREEN || s.context.offWidth < s.width ||
      s.context.offHeight < s.height)
    fail(kWhere, "MuJoCo made no " + std::to_string(s.width) + " x " + std::to_string(s.height) +
                     " offscreen framebuffer");
}

// Poses every body of the model at frame t (kinematics only) and aims the camera.
void pose_frame(Renderer::State& s, int64_t t) {
  const RenderClip& clip = *s.clip;
  const mjModel* m = s.model.get();
  mjData* d = s.data.get();
  for (size_t i = 0; i < clip.qpos.size(); ++i) {
    double* q = d->qpos + clip.qpos_adr[i];
    std::copy_n(clip.qpos[i].data() + t * kHumanoidNq, kHumanoidNq, q);
    mju_normalize4(q + 3);  // stored as float32: re-normalise the root quaternion
  }
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_camlight(m, d);  // fixed and tracking cameras, lights
  if (s.camera.type == mjCAMERA_FREE) {
    const Eigen::Vector4d& f = s.follow[t];
    for (int k = 0; k < 3; ++k) s.camera.lookat[k] = f[k];
    s.camera.distance = f[3];
  }
}

void add_geom(mjvScene& scn, int type, const mjtNum size[3], const mjtNum pos[3],
              const float rgba[4]) {
  if (scn.ngeom >= scn.maxgeom) return;  // sized in make_gl_context: not reached
  mjvGeom* g = scn.geoms + scn.ngeom;
  mjv_initGeom(g, type, size, pos, nullptr, rgba);
  g->category = mjCAT_DECOR;
  g->objtype = mjOBJ_UNKNOWN;
  g->objid = -1;
  g->segid = scn.ngeom++;
}

// Every skeleton of frame t as spheres at the joints and capsules along the bones.
void add_skeletons(Renderer::State& s, int64_t t) {
  for (size_t i = 0; i < s.clip->skeletons.size(); ++i) {
    const Motion& motion = s.clip->skeletons[i];
    const float* rgba = kPersonRgba[i % kPersonRgba.size()].data();
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Vector3d p = motion.joint_d(t, j);
      const double r = j == kHead ? kHeadRadius_m : kJointRadius_m;
      const mjtNum size[3] = {r, r, r};
      add_geom(s.scene, mjGEOM_SPHERE, size, p.data(), rgba);
      if (kParents[j] < 0 || s.scene.ngeom >= s.scene.maxgeom) continue;
      const Eigen::Vector3d a = motion.joint_d(t, kParents[j]);
      add_geom(s.scene, mjGEOM_CAPSULE, size, p.data(), rgba);
      mjv_makeConnector(s.scene.geoms + s.scene.ngeom - 1, mjGEOM_CAPSULE, kBoneRadius_m, a.x(),
                        a.y(), a.z(), p.x(), p.y(), p.z());
    }
  }
}

}  // namespace

Renderer::Renderer(const RenderClip& clip, const RenderOptions& options) {
  check_options(clip, options);  // before EGL: bad options fail the same without a display
  state_ = std::make_unique<State>();
  State& s = *state_;
  s.clip = &clip;
  s.width = options.width;
  s.height = options.height;
  s.model.reset(mj_copyModel(nullptr, clip.model));
  s.model->vis.global.offwidth = s.width;  // mjr_makeContext sizes the offscreen buffer by these
  s.model->vis.global.offheight = s.height;
  colour_persons(*s.model, clip.num_persons());
  // llvmpipe renders on the CPU: 2 samples per pixel cost 2x the frame time (4, MuJoCo's
  // default, 3x), a 4096 shadow map (flat.xml's) about 1.3x a 2048 one (2 cores, sim/README.md)
  s.model->vis.quality.offsamples = options.multisamples;
  s.model->vis.quality.shadowsize = std::min(s.model->vis.quality.shadowsize, kShadowMapSize);
  s.data.reset(mj_makeData(s.model.get()));
  setup_camera(s, options);
  make_gl_context(s);
  // a reflective ground draws the scene twice (1.2-1.5x the frame time) for a faint mirror image
  s.scene.flags[mjRND_REFLECTION] = 0;
  s.scene.flags[mjRND_SHADOW] = options.shadows ? 1 : 0;
  s.bottom_up.resize(3 * size_t(s.width) * s.height);
  s.image.resize(s.bottom_up.size());
}

Renderer::~Renderer() = default;

int Renderer::width() const { return state_->width; }
int Renderer::height() const { return state_->height; }
int64_t Renderer::num_frames() const { return state_->clip->num_frames(); }

std::span<const uint8_t> Renderer::render_frame(int64_t t) {
  State& s = *state_;
  if (t < 0 || t >= num_frames())
    fail(kWhere, "frame " + std::to_string(t) + " out of range (the clip has " +
                     std::to_string(num_frames()) + " frames: 0 to " +
                     std::to_string(num_frames() - 1) + ")");
  s.egl.make_current();
  pose_frame(s, t);
  mjv_updateScene(s.model.get(), s.data.get(), &s.option, nullptr, &s.camera, mjCAT_ALL, &s.scene);
  add_skeletons(s, t);
  const mjrRect viewport = {0, 0, s.width, s.height};
  mjr_render(viewport, &s.scene, &s.context);
  mjr_readPixels(s.bottom_up.data(), nullptr, viewport, &s.context);
  // OpenGL's rows run bottom-up; images run top-down
  const size_t row = 3 * size_t(s.width);
  for (int y = 0; y < s.height; ++y)
    std::memcpy(s.image.data() + y * row, s.bottom_up.data() + (s.height - 1 - y) * row, row);
  return s.image;
}

// ---- files ----

void render_png(const RenderClip& clip, const RenderOptions& options, int64_t frame,
                const std::filesystem::path& out) {
  Renderer renderer(clip, options);
  const std::span<const uint8_t> rgb = renderer.render_frame(frame);
  write_file_atomic(out, png_encode(renderer.width(), renderer.height(), rgb));
}

namespace {

std::string format_number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", v);
  return buffer;
}

// ffmpeg's arguments: raw RGB24 frames on stdin, H.264 (or MPEG-4 part 2) to `file`.
std::vector<std::string> ffmpeg_args(int width, int height, double fps,
                                     const std::filesystem::path& file) {
  std::vector<std::string> a = {"-hide_banner",
                                "-loglevel",
                                "error",
                                "-y",
                                "-f",
                                "rawvideo",
                                "-pixel_format",
                                "rgb24",
                                "-video_size",
                                std::to_string(width) + "x" + std::to_string(height),
                                "-framerate",
                                format_number(fps),
                                "-i",
                                "-",
                                "-an"};
  if (ffmpeg_has_libx264())
    a.insert(a.end(), {"-c:v", "libx264", "-preset", "veryfast", "-crf", "20"});
  else
    a.insert(a.end(), {"-c:v", "mpeg4", "-q:v", "3"});
  a.insert(a.end(), {"-pix_fmt", "yuv420p", file.string()});
  return a;
}

// The temporary beside out: ".<stem>.tmp-<pid><extension>" (ffmpeg picks the container from
// the extension).
std::filesystem::path temporary_beside(const std::filesystem::path& out) {
  std::string name = ".";  // appended: GCC 12 warns falsely (-Wrestrict) on "." + string
  name += out.stem().string();
  name += ".tmp-" + std::to_string(::getpid());
  name += out.extension().string();
  return out.parent_path() / name;
}

void check_video_target(const RenderOptions& o, const std::filesystem::path& out) {
  if (o.width % 2 != 0 || o.height % 2 != 0)
    fail(out.string(), "video size " + std::to_string(o.width) + " x " + std::to_string(o.height) +
                           " must be even (H.264 4:2:0)");
  if (out.extension().empty()) fail(out.string(), "no file extension (e.g. .mp4) for the video");
  const std::filesystem::path folder = out.parent_path().empty() ? "." : out.parent_path();
  if (!std::filesystem::is_directory(folder))
    fail(out.string(), "folder " + folder.string() + " does not exist");
  if (std::filesystem::is_directory(out)) fail(out.string(), "is a folder");
  if (!(o.video_fps >= 0.0 && o.video_fps <= kMaxFps))
    fail(out.string(), "video fps " + format_number(o.video_fps) + " (0 < fps <= 1000)");
}

// Renders every video frame into ffmpeg and waits for it to finish writing `file`.
void encode_frames(Renderer& renderer, double clip_fps, double video_fps,
                   const std::filesystem::path& file, const std::string& where,
                   const std::function<void(int64_t, int64_t)>& progress) {
  const int64_t T = renderer.num_frames();
  const double duration_s = (T - 1) / clip_fps;
  const int64_t frames = static_cast<int64_t>(std::floor(duration_s * video_fps + 1e-9)) + 1;
  FfmpegPipe ffmpeg(ffmpeg_args(renderer.width(), renderer.height(), video_fps, file), where);
  for (int64_t k = 0; k < frames; ++k) {
    const int64_t t = std::min(T - 1, static_cast<int64_t>(std::lround(k * clip_fps / video_fps)));
    ffmpeg.write(renderer.render_frame(t));
    if (progress) progress(k + 1, frames);
  }
  ffmpeg.finish();
}

}  // namespace

void render_video(const RenderClip& clip, const RenderOptions& options,
                  const std::filesystem::path& out,
                  const std::function<void(int64_t, int64_t)>& progress) {
  check_video_target(options, out);
  Renderer renderer(clip, options);
  const double video_fps = options.video_fps > 0.0 ? options.video_fps : clip.fps;
  const std::filesystem::path temporary = temporary_beside(out);
  try {
    encode_frames(renderer, clip.fps, video_fps, temporary, out.string(), progress);
    std::filesystem::rename(temporary, out);
  } catch (const std::filesystem::filesystem_error& e) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    fail(out.string(), std::string("cannot write the video: ") + e.code().message());
  } catch (const Error& e) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    // ffmpeg's messages name the temporary file, which no longer exists: name out instead
    std::string message = e.what();
    for (size_t at; (at = message.find(temporary.string())) != std::string::npos;)
      message.replace(at, temporary.string().size(), out.string());
    throw Error(message);
  }
}

double render_frames_per_s(const RenderClip& clip, const RenderOptions& options, int frames) {
  Renderer renderer(clip, options);
  renderer.render_frame(0);  // warm-up: shaders, textures, shadow map
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < frames; ++k) renderer.render_frame(k % renderer.num_frames());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return frames / std::max(seconds, 1e-9);
}

}  // namespace umf
