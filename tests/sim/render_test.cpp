// Tests for render.cpp: a 3-frame video of a retargeted CMU clip that ffprobe decodes with the
// right size and frame count; a PNG still that ffmpeg decodes to exactly the rendered pixels,
// with the person visible against the arena; skeleton-only clips; bad input throws one line and
// leaves no file. EGL must work here: there is no skip (the CI machine renders like this one).
#include "umf/sim/render.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "cli_run.h"
#include "errors.h"
#include "test_paths.h"
#include "umf/motion/importers.h"
#include "umf/motion/io.h"
#include "umf/retarget/hinges.h"
#include "umf/retarget/ik.h"

namespace umf {
namespace {

namespace fs = std::filesystem;

fs::path template_dir() { return test::source_dir() / "models" / "humanoid"; }
fs::path flat_xml() { return test::source_dir() / "scenes" / "flat.xml"; }

// The CMU clip cut to its first `frames` frames at 120 Hz (12 give 3 frames at 30 fps).
fs::path cmu_cut(const fs::path& dir, int frames) {
  std::ifstream in(test::kCmuBvh);
  std::string text, line;
  while (std::getline(in, line) && line.rfind("MOTION", 0) != 0) text += line + "\n";
  text += "MOTION\nFrames: " + std::to_string(frames) + "\n";
  std::getline(in, line);  // Frames: 2752
  std::getline(in, line);  // Frame Time: .0083333
  text += line + "\n";
  for (int i = 0; i < frames && std::getline(in, line); ++i) text += line + "\n";
  const fs::path path = dir / "cmu_cut.bvh";
  write_file_atomic(path, text);
  return path;
}

// One retargeted person (3 frames of CMU 01_01 at 30 fps) in the flat arena.
struct RetargetedClip {
  Scene scene;
  SimScene sim;
  RenderClip clip;
};

std::unique_ptr<RetargetedClip> retargeted_clip(const fs::path& dir) {
  auto r = std::make_unique<RetargetedClip>();
  r->scene = import_bvh(cmu_cut(dir, 12), BvhImportOptions{});
  const std::vector<RetargetResult> results = retarget_scene(r->scene, {}, template_dir());
  r->sim = build_sim_scene({results[0].humanoid}, flat_xml());
  r->clip = render_clip_bodies(r->sim, {results[0].qpos}, r->scene.fps());
  return r;
}

// Pixels (of 3 bytes) where two images of equal size differ by more than 24 in a channel.
int64_t differing_pixels(std::span<const uint8_t> a, std::span<const uint8_t> b) {
  int64_t n = 0;
  for (size_t k = 0; k + 2 < a.size(); k += 3)
    for (size_t c = 0; c < 3; ++c)
      if (std::abs(int(a[k + c]) - int(b[k + c])) > 24) {
        ++n;
        break;
      }
  return n;
}

std::vector<uint8_t> copy_of(std::span<const uint8_t> image) {
  return std::vector<uint8_t>(image.begin(), image.end());
}

TEST(RenderTest, ThreeFrameVideoOfARetargetedClipDecodesWithItsSizeAndFrameCount) {
  const fs::path dir = test::scratch_dir();
  const auto r = retargeted_clip(dir);
  ASSERT_EQ(r->clip.num_frames(), 3);
  const fs::path out = dir / "clip.mp4";
  std::vector<int64_t> seen;
  render_video(r->clip, {}, out, [&](int64_t done, int64_t total) {
    EXPECT_EQ(total, 3);
    seen.push_back(done);
  });
  EXPECT_EQ(seen, (std::vector<int64_t>{1, 2, 3}));
  EXPECT_EQ(test::shell_output("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                               "stream=width,height,nb_read_frames -of csv=p=0 " +
                               out.string()),
            "640,480,3\n");
  for (const auto& entry : fs::directory_iterator(dir))  // no temporary left behind
    EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos) << entry.path();
}

TEST(RenderTest, PngStillDecodesToTheRenderedPixelsAndShowsThePerson) {
  const fs::path dir = test::scratch_dir();
  const auto r = retargeted_clip(dir);
  RenderOptions o;
  o.width = 320;
  o.height = 240;
  o.camera = RenderCamera::kFixed;
  const fs::path png = dir / "still.png";
  render_png(r->clip, o, 1, png);
  const std::string decoded =
      test::shell_output("ffmpeg -v error -i " + png.string() + " -f rawvideo -pix_fmt rgb24 -");
  Renderer renderer(r->clip, o);
  const std::span<const uint8_t> frame = renderer.render_frame(1);
  ASSERT_EQ(decoded.size(), frame.size());
  EXPECT_TRUE(std::equal(frame.begin(), frame.end(), decoded.begin(),
                         [](uint8_t a, char b) { return a == static_cast<uint8_t>(b); }));
  // the same frame with the person 100 m away: the arena alone
  RenderClip away = r->clip;
  for (int64_t t = 0; t < away.num_frames(); ++t) away.qpos[0][t * kHumanoidNq] += 100.0;
  Renderer empty(away, o);
  const std::span<const uint8_t> arena = empty.render_frame(1);
  const int64_t person = differing_pixels(frame, arena);
  EXPECT_GT(person, 320 * 240 / 200) << "the person covers too few pixels";
  EXPECT_LT(person, 320 * 240 / 2);
  EXPECT_GT(differing_pixels(arena, std::vector<uint8_t>(arena.size(), arena[0])), 1000)
      << "a blank image";
}

TEST(RenderTest, SkeletonOnlyClipsDrawEveryPersonInTheBareArena) {
  const fs::path dir = test::scratch_dir();
  const Scene scene = import_bvh(cmu_cut(dir, 12), BvhImportOptions{});
  const MjModelPtr arena = mj_load_xml_text(read_file_text(flat_xml()), flat_xml().string());
  Motion second = scene.people[0];
  for (size_t k = 1; k < second.p_W.size(); k += 3) second.p_W[k] += 1.5f;  // 1.5 m to the left
  const RenderClip clip = render_clip_skeletons(*arena, {scene.people[0], second});
  ASSERT_EQ(clip.num_persons(), 2);
  RenderOptions o;
  o.width = 320;
  o.height = 240;
  Renderer two(clip, o);
  const std::vector<uint8_t> drawn = copy_of(two.render_frame(2));
  Motion gone = scene.people[0];
  for (size_t k = 0; k < gone.p_W.size(); k += 3) gone.p_W[k] += 100.0f;
  const RenderClip far_away = render_clip_skeletons(*arena, {gone, gone});
  o.camera = RenderCamera::kFixed;  // the follow camera would follow them away
  Renderer fixed_two(clip, o), fixed_none(far_away, o);
  const std::vector<uint8_t> with = copy_of(fixed_two.render_frame(2));
  EXPECT_GT(differing_pixels(with, fixed_none.render_frame(2)), 200);
  EXPECT_GT(differing_pixels(drawn, with), 200) << "follow and fixed cameras look alike";
  const fs::path out = dir / "skeletons.mp4";
  render_video(clip, o, out);
  EXPECT_EQ(test::shell_output("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                               "stream=width,height,nb_read_frames -of csv=p=0 " +
                               out.string()),
            "320,240,3\n");
}

TEST(RenderTest, VideoFpsPicksTheNearestClipFrames) {
  const fs::path dir = test::scratch_dir();
  const auto r = retargeted_clip(dir);  // 3 frames at 30 fps: 1/15 s
  RenderOptions o;
  o.width = 64;
  o.height = 48;
  o.video_fps = 60.0;
  const fs::path out = dir / "sixty.mp4";
  render_video(r->clip, o, out);
  EXPECT_EQ(test::shell_output("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                               "stream=nb_read_frames -of csv=p=0 " +
                               out.string()),
            "5\n");
}

TEST(RenderTest, BadInputThrowsOneLineAndWritesNothing) {
  const fs::path dir = test::scratch_dir();
  const auto r = retargeted_clip(dir);
  RenderOptions o;
  EXPECT_EQ(test::error_of([] { render_camera_parse("sideways"); }),
            "--camera 'sideways': expected follow or fixed");
  o.width = 0;
  EXPECT_EQ(test::error_of([&] { Renderer x(r->clip, o); }),
            "--width 0: expected 16 to 4096 pixels");
  o.width = 64;
  o.height = 5000;
  EXPECT_EQ(test::error_of([&] { Renderer x(r->clip, o); }),
            "--height 5000: expected 16 to 4096 pixels");
  o.height = 48;
  EXPECT_EQ(test::error_of([&] { render_png(r->clip, o, 3, dir / "late.png"); }),
            "render: frame 3 out of range (the clip has 3 frames: 0 to 2)");
  EXPECT_FALSE(fs::exists(dir / "late.png"));
  const fs::path nowhere = dir / "no" / "such" / "v.mp4";
  EXPECT_EQ(test::error_of([&] { render_video(r->clip, o, nowhere); }),
            nowhere.string() + ": folder " + nowhere.parent_path().string() + " does not exist");
  o.width = 65;
  EXPECT_EQ(test::error_of([&] { render_video(r->clip, o, dir / "odd.mp4"); }),
            (dir / "odd.mp4").string() + ": video size 65 x 48 must be even (H.264 4:2:0)");
  o.width = 64;
  o.camera = RenderCamera::kFixed;
  o.fixed_camera = "balcony";
  EXPECT_EQ(test::error_of([&] { Renderer x(r->clip, o); }),
            "render: the scene file has no camera 'balcony' (--camera fixed)");
  // ffmpeg refuses the container: its message, and no file
  o.fixed_camera = "overview";
  const fs::path unknown = dir / "v.unknownext";
  const std::string error = test::error_of([&] { render_video(r->clip, o, unknown); });
  EXPECT_EQ(error.rfind(unknown.string() + ": ffmpeg ", 0), 0u) << error;
  EXPECT_NE(error.find("exit status 1"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos);
  for (const auto& entry : fs::directory_iterator(dir))
    EXPECT_TRUE(entry.path().extension() == ".bvh") << "left behind: " << entry.path();
  EXPECT_EQ(test::error_of([&] { render_clip_bodies(r->sim, {}, 30.0); }),
            "render: 0 qpos trajectories for 1 persons");
}

TEST(RenderTest, FramesPerSecondAt640x480ForOneAndTwoPersons) {
  const fs::path dir = test::scratch_dir();
  const Scene scene = import_bvh(cmu_cut(dir, 12), BvhImportOptions{});
  Scene pair = scene;
  pair.people.push_back(scene.people[0]);
  for (size_t k = 1; k < pair.people[1].p_W.size(); k += 3) pair.people[1].p_W[k] += 1.0f;
  for (const Scene* s : std::vector<const Scene*>{&scene, &pair}) {
    const std::vector<RetargetResult> results = retarget_scene(*s, {}, template_dir());
    std::vector<Humanoid> humanoids;
    std::vector<std::vector<double>> qpos;
    for (const RetargetResult& res : results) {
      humanoids.push_back(res.humanoid);
      qpos.push_back(res.qpos);
    }
    const SimScene sim = build_sim_scene(humanoids, flat_xml());
    const RenderClip clip = render_clip_bodies(sim, qpos, s->fps());
    RenderOptions no_shadows;
    no_shadows.shadows = false;
    const double fps = render_frames_per_s(clip, {}, 10);
    const double fps_no_shadows = render_frames_per_s(clip, no_shadows, 10);
    std::printf("render 640x480, %d person(s): %.1f frames/s (no shadows %.1f)\n", s->num_people(),
                fps, fps_no_shadows);
    EXPECT_GT(fps, 1.0);  // a timing print, not a benchmark (tests run side by side)
  }
}

}  // namespace
}  // namespace umf
