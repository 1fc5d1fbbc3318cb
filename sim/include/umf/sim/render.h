// Headless rendering of umf scenes: frames of N humanoids (a SimScene and each person's qpos) or
// of N joint skeletons (Motions drawn as spheres and capsules in a bare arena), as RGB images, a
// PNG still or a video encoded by an ffmpeg child process.
//
// Dimensions: N = persons, T = frames, W x H = image width x height in pixels; an image is
// (H, W, 3) bytes, RGB24, rows top-down. Per person qpos: (T, 70) (hinges.h layout: root xyz,
// root quaternion w first, 63 hinges).
//
// How: an OpenGL context from EGL without any window system (Mesa's surfaceless platform, which
// renders on the CPU with llvmpipe when there is no GPU); MuJoCo's own renderer draws into its
// offscreen framebuffer (mjr_setBuffer(mjFB_OFFSCREEN)), sized to the image (the Renderer keeps
// a copy of the model with <visual><global offwidth offheight> set to W x H), and mjr_readPixels
// reads it back (bottom-up rows, flipped here). Poses come from mj_kinematics: no physics.
// For speed on the CPU the Renderer draws without multisampling (RenderOptions::multisamples),
// with shadow maps of at most 2048 pixels and without the ground's reflection.
//
// Cameras: kFixed is the scene file's camera named "overview" (scenes/flat.xml, step.xml);
// kFollow is a free camera at the scene's default azimuth / elevation looking at the persons'
// mean pelvis, smoothed over a 1 s window so that the picture does not bob with every step, and
// backing off as the persons spread apart (see render.cpp, follow_camera_track).
//
// Units: metres, radians, seconds, Hz; world frame W (Z-up, X forward, Y left).
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "umf/motion/motion.h"
#include "umf/sim/scene_builder.h"

namespace umf {

inline constexpr int kMinRenderSize = 16;  // pixels, either side
inline constexpr int kMaxRenderSize =
    4096;  // pixels, either side (llvmpipe's texture limit is 8192)

enum class RenderCamera { kFollow, kFixed };

// "follow" / "fixed" -> RenderCamera; throws Error("--camera 'x': expected follow or fixed").
RenderCamera render_camera_parse(const std::string& name);

struct RenderOptions {
  int width = 640;   // pixels, kMinRenderSize .. kMaxRenderSize (even for video: H.264 4:2:0)
  int height = 480;  // pixels
  RenderCamera camera = RenderCamera::kFollow;
  std::string fixed_camera = "overview";  // the scene camera kFixed looks through
  int multisamples = 0;    // anti-aliasing samples per pixel, 0..16: on llvmpipe 2 already halve
                           // the frame rate (render.cpp), so none by default
  bool shadows = true;     // the lights' shadows (about 2.5x the frame time on llvmpipe)
  double video_fps = 0.0;  // frame rate of the video, Hz; 0: the clip's. Another rate shows the
                           // clip's frame nearest each video frame's time (no interpolation)
};

// What to draw, frame by frame. Build it with render_clip_bodies or render_clip_skeletons; it
// refers to (does not own) the model, which must outlive it and every Renderer made from it.
struct RenderClip {
  const mjModel* model = nullptr;         // the scene with its persons, or a bare arena
  double fps = 30.0;                      // frames per second of qpos / skeletons, Hz
  std::vector<int> qpos_adr;              // N: first qpos of each person in model (bodies)
  std::vector<std::vector<double>> qpos;  // N x (T, 70) (bodies; empty for skeletons)
  std::vector<Motion> skeletons;          // N motions of T frames (skeletons; empty for bodies)

  int num_persons() const;
  int64_t num_frames() const;
};

// N humanoids of a SimScene under per-person qpos (N vectors of T * 70 values, equal T).
// Throws Error("render: ...") for a count that does not match the scene's persons, unequal or
// zero frame counts, a qpos length that is not a multiple of 70, non-finite values, fps <= 0.
RenderClip render_clip_bodies(const SimScene& scene, std::vector<std::vector<double>> qpos,
                              double fps);

// N joint skeletons (umf joint order, bones kParents) in an arena model (a scene file compiled
// alone). Throws Error("render: ...") for no persons, unequal frame counts or fps.
RenderClip render_clip_skeletons(const mjModel& arena, std::vector<Motion> people);

// Renders frames of one clip. Owns its OpenGL context (EGL), a copy of the model (offscreen size,
// per-person colours), an mjData, MuJoCo's abstract scene and its GPU-side context; refers to
// the clip, which must outlive it. Not copyable; use it on one thread (EGL binds a context to
// the thread that makes it current).
class Renderer {
 public:
  // Throws Error("render: no EGL display (...)") / ("render: ...") when no OpenGL context can
  // be made, and Error naming the camera or size when the options are wrong for the clip.
  Renderer(const RenderClip& clip, const RenderOptions& options);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  int width() const;
  int height() const;
  int64_t num_frames() const;  // of the clip

  // Frame t (0 <= t < num_frames(), else Error "render: frame t out of range") as an (H, W, 3)
  // RGB24 image, rows top-down; the span is valid until the next call.
  std::span<const uint8_t> render_frame(int64_t t);

  struct State;  // opaque: EGL and MuJoCo state (render.cpp)

 private:
  std::unique_ptr<State> state_;
};

// Encodes an (H, W, 3) RGB24 image, rows top-down, as a PNG (8-bit RGB, zlib, no filter).
std::vector<uint8_t> png_encode(int width, int height, std::span<const uint8_t> rgb);

// Frame `frame` of the clip as a PNG file, written atomically. Throws Error naming out when it
// cannot be written.
void render_png(const RenderClip& clip, const RenderOptions& options, int64_t frame,
                const std::filesystem::path& out);

// The whole clip as a video (H.264 in the container ffmpeg picks from out's extension, e.g.
// .mp4; MPEG-4 part 2 where ffmpeg lacks libx264), frames piped raw to an ffmpeg child that
// writes a temporary file beside out, renamed over out when ffmpeg succeeds. progress(done,
// total) is called after each frame. Throws Error naming out when ffmpeg is missing, fails or
// stops reading (its last message line in the error), and for an odd width or height; on any
// error out is left untouched and the temporary file removed.
void render_video(const RenderClip& clip, const RenderOptions& options,
                  const std::filesystem::path& out,
                  const std::function<void(int64_t, int64_t)>& progress = nullptr);

// For benchmarks: renders `frames` frames of the clip (cycling through it) to memory after one
// warm-up frame and returns frames per second (rendering and read-back; no encoding).
double render_frames_per_s(const RenderClip& clip, const RenderOptions& options, int frames);

}  // namespace umf
