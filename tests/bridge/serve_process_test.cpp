// The bridge across processes: a real `umf serve` child on ephemeral loopback ports, talked to by
// this process's clients, by `umf subscribe` and by the example controller.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <fstream>

#include "child_process.h"
#include "cli_run.h"
#include "errors.h"
#include "fixtures.h"
#include "stream_checks.h"
#include "test_paths.h"
#include "umf/motion/scene_io.h"

namespace umf::bridge {
namespace {

using namespace test_checks;
using test::ChildProcess;
using test::error_of;
using test::run_umf;

namespace fs = std::filesystem;

// `umf serve` with the given extra arguments, its endpoints read from its first line.
struct ServeChild {
  ServeChild(const std::vector<std::string>& extra, const fs::path& dir) {
    std::vector<std::string> args = {"serve", "--pub", "tcp://127.0.0.1:*", "--ctl",
                                     "tcp://127.0.0.1:*"};
    args.insert(args.end(), extra.begin(), extra.end());
    child = std::make_unique<ChildProcess>(test::cli_path().string(), args,
                                           (dir / "serve.err").string());
    const std::optional<std::string> line = child->read_line(10s);
    if (line) {
      const test::ServeEndpoints e = test::parse_serve_line(*line);
      endpoints = {e.pub, e.ctl, std::nullopt};
    }
    while (auto more = child->read_line(5s))  // the scene lines, up to "ready"
      if (more->starts_with("ready")) break;
  }
  std::unique_ptr<ChildProcess> child;
  Endpoints endpoints;
};

class ServeProcess : public ::testing::Test {
 protected:
  // One server for the suite: the retargeted CMU cut ("cmu"), a long and a big synthetic scene.
  static void SetUpTestSuite() {
    // (test::scratch_dir() needs a running test; CTest runs each test of the suite in its own
    // process, side by side, so the folder is per process)
    dir_ = new fs::path(fs::temp_directory_path() / "umf-tests" /
                        ("ServeProcess.suite." + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    const fs::path bvh = test::cmu_bvh_cut(*dir_, 480);  // 4 s: 120 frames at 30 fps
    const fs::path imported = *dir_ / "imported.npz";
    cmu_ = new fs::path(*dir_ / "cmu.npz");
    ASSERT_EQ(run_umf("import bvh " + bvh.string() + " --out " + imported.string(), *dir_).exit_code, 0);
    ASSERT_EQ(run_umf("retarget " + imported.string() + " --out " + cmu_->string(), *dir_).exit_code, 0);
    scene_write(*dir_ / "long.npz", synthetic_scene(1, 400, false));
    scene_write(*dir_ / "big.npz", synthetic_scene(8, 3000, true));
    // no model: streaming is what this suite is about (ServeProcessGenerate tests generate)
    serve_ = new ServeChild({"--hwm", "100", "--model", "none", cmu_->string(),
                             (*dir_ / "long.npz").string(), (*dir_ / "big.npz").string()},
                            *dir_);
  }
  static void TearDownTestSuite() {
    delete serve_;
    std::error_code ec;
    fs::remove_all(*dir_, ec);
    delete cmu_;
    delete dir_;
  }
  void SetUp() override {
    ASSERT_FALSE(serve_->endpoints.pub.empty()) << "umf serve did not start: "
                                                << test::slurp(*dir_ / "serve.err");
  }
  const Endpoints& endpoints() const { return serve_->endpoints; }

  static fs::path* dir_;
  static fs::path* cmu_;
  static ServeChild* serve_;
};
fs::path* ServeProcess::dir_ = nullptr;
fs::path* ServeProcess::cmu_ = nullptr;
ServeChild* ServeProcess::serve_ = nullptr;

TEST_F(ServeProcess, SubscribeRecordsTheRetargetedSceneBitForBit) {
  const fs::path dir = test::scratch_dir();
  const test::RunResult r = run_umf("subscribe --pub " + endpoints().pub + " --ctl " +
                                        endpoints().ctl + " --scene cmu --play --rate 10 --print --record " +
                                        (dir / "recorded.npz").string(),
                                    dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::slurp(dir / "recorded.npz"), test::slurp(*cmu_));
  EXPECT_NE(r.out.find("cmu frame 119 t 3.967"), std::string::npos) << r.out.substr(0, 300);
  EXPECT_NE(r.out.find("cmu end (finished): 120 frames sent"), std::string::npos);
  EXPECT_NE(r.err.find("0 missed"), std::string::npos) << r.err;
}

TEST_F(ServeProcess, PlaybackArrivesInOrderAndComplete) {
  const Scene recorded = play_and_record(endpoints(), "cmu", 100.0);
  const Scene source = scene_read(*cmu_);
  ASSERT_EQ(recorded.num_people(), source.num_people());
  EXPECT_EQ(recorded.people[0].p_W, source.people[0].p_W);
  EXPECT_EQ(recorded.extra_arrays.at("qpos").data, source.extra_arrays.at("qpos").data);
}

TEST_F(ServeProcess, LateJoinerGetsTheHeader) { check_late_joiner(endpoints(), "long"); }

TEST_F(ServeProcess, PauseSeekResumeRateStop) { check_pause_seek_rate(endpoints(), "long"); }

TEST_F(ServeProcess, MalformedRequestsAreAnsweredWhileServing) {
  check_malformed_requests(endpoints(), "cmu");
}

TEST_F(ServeProcess, StalledSubscriberDoesNotSlowOthers) {
  check_stalled_subscriber(endpoints(), "big");
}

TEST_F(ServeProcess, ExampleControllerTracksTheStream) {
#ifndef UMF_PD_CONTROLLER_PATH
  GTEST_SKIP() << "the example controller is not built";
#else
  const fs::path dir = test::scratch_dir();
  const std::string command = std::string(UMF_PD_CONTROLLER_PATH) + " --pub " + endpoints().pub +
                              " --ctl " + endpoints().ctl + " --scene cmu --play > " +
                              (dir / "out.txt").string() + " 2> " + (dir / "err.txt").string();
  ASSERT_EQ(std::system(command.c_str()), 0) << test::slurp(dir / "err.txt");
  const std::string out = test::slurp(dir / "out.txt");
  EXPECT_NE(out.find("frame"), std::string::npos) << out;
#endif
}

// The Python client of docs/PROTOCOL.md, section 10, run as written (endpoints, scene and rate
// substituted) against the server: the document is enough to write a working client.
TEST_F(ServeProcess, PythonExampleOfTheProtocolDocumentWorks) {
  if (std::system("/usr/bin/python3 -c 'import zmq, numpy' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 with zmq and numpy not found (scripts/setup installs them)";
  const std::string doc = test::slurp(test::source_dir() / "docs" / "PROTOCOL.md");
  const size_t begin = doc.find("```python\n"), end = doc.find("```", begin + 9);
  ASSERT_NE(begin, std::string::npos);
  std::string code = doc.substr(begin + 10, end - begin - 10);
  const auto substitute = [&](const std::string& from, const std::string& to) {
    const size_t at = code.find(from);
    ASSERT_NE(at, std::string::npos) << "the example no longer contains " << from;
    code.replace(at, from.size(), to);
  };
  substitute("tcp://127.0.0.1:5555", endpoints().ctl);
  substitute("tcp://127.0.0.1:5556", endpoints().pub);
  substitute("scene = \"pair\"", "scene = \"cmu\"");
  substitute("rate=1.0", "rate=10.0");
  const fs::path dir = test::scratch_dir();
  std::ofstream(dir / "client.py") << code;
  const std::string out = test::shell_output("timeout 60 /usr/bin/python3 " +
                                             (dir / "client.py").string() + " 2>&1");
  EXPECT_NE(out.find("done: 120 sent, 0 missed"), std::string::npos) << out.substr(0, 2000);
  EXPECT_NE(out.find("119 3.966"), std::string::npos) << out.substr(0, 500);  // frame, time
}

TEST(ServeProcessCurve, AcceptsTheClientKeysAndNothingElse) {
  const fs::path dir = test::scratch_dir();
  ASSERT_EQ(run_umf("keys generate " + (dir / "keys").string(), dir).exit_code, 0);
  ASSERT_EQ(run_umf("keys generate " + (dir / "other").string(), dir).exit_code, 0);
  const test::RunResult again = run_umf("keys generate " + (dir / "keys").string(), dir);
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.err.find("exists already"), std::string::npos) << again.err;
  EXPECT_EQ(fs::status(dir / "keys" / "client.key").permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write);
  scene_write(dir / "pair.npz", synthetic_scene(2, 60, true));
  ServeChild serve({"--curve", (dir / "keys").string(), (dir / "pair.npz").string()}, dir);
  ASSERT_FALSE(serve.endpoints.pub.empty()) << test::slurp(dir / "serve.err");

  Endpoints right = serve.endpoints;
  right.curve = read_client_keys(dir / "keys");
  EXPECT_EQ(play_and_record(right, "pair", 100.0).num_frames(), 60);
  const test::RunResult sub = run_umf("subscribe --curve " + (dir / "keys").string() + " --pub " +
                                          right.pub + " --ctl " + right.ctl +
                                          " --scene pair --play --rate 10 --record " +
                                          (dir / "rec.npz").string(),
                                      dir);
  ASSERT_EQ(sub.exit_code, 0) << sub.err;
  EXPECT_EQ(test::slurp(dir / "rec.npz"), test::slurp(dir / "pair.npz"));

  Endpoints wrong = serve.endpoints;
  wrong.curve = read_client_keys(dir / "other");
  wrong.curve->server_public = right.curve->server_public;  // the right server, unknown client
  Subscriber rejected(wrong.pub, client_options(wrong));
  rejected.subscribe_scene("pair");
  EXPECT_NE(error_of([&] { rejected.wait_for_header("pair", 700ms); }).find("no header"),
            std::string::npos);
  ControlClient control(wrong.ctl, client_options(wrong, 500ms));
  EXPECT_NE(error_of([&] { control.request(json{{"cmd", "list"}}); }).find("no reply"),
            std::string::npos);
  const test::RunResult plain = run_umf("subscribe --pub " + right.pub + " --scene pair --timeout 1", dir);
  EXPECT_EQ(plain.exit_code, 1);
  EXPECT_NE(plain.err.find("no header of scene 'pair'"), std::string::npos) << plain.err;
}

void check_signal_stops_cleanly(int sig) {
  const fs::path dir = test::scratch_dir();
  scene_write(dir / "long.npz", synthetic_scene(1, 3000, false));
  ServeChild serve({(dir / "long.npz").string()}, dir);
  ASSERT_FALSE(serve.endpoints.pub.empty()) << test::slurp(dir / "serve.err");
  Subscriber sub(serve.endpoints.pub);
  sub.subscribe_scene("long");
  sub.wait_for_header("long", 5s);
  ControlClient control(serve.endpoints.ctl);
  play(control, "long", 1.0);
  StreamMessage m;
  ASSERT_TRUE(next_frame(sub, "long", m));
  serve.child->signal(sig);
  EXPECT_EQ(serve.child->wait(5s), 0) << test::slurp(dir / "serve.err");
  bool ended = false;
  while (!ended && sub.receive(m, 2s)) ended = m.kind == MessageKind::kEnd && m.end.reason == "stopped";
  EXPECT_TRUE(ended);
  EXPECT_NE(test::slurp(dir / "serve.err").find("umf serve: stopped after"), std::string::npos);
}

TEST(ServeProcessSignals, SigtermStopsCleanly) { check_signal_stops_cleanly(SIGTERM); }
TEST(ServeProcessSignals, SigintStopsCleanly) { check_signal_stops_cleanly(SIGINT); }

// `umf serve` with the bundled model makes a scene for `umf subscribe --generate` and streams it;
// with --model none it says that it has no model.
TEST(ServeProcessGenerate, SubscribeGeneratesAndRecordsAScene) {
  const fs::path dir = test::scratch_dir();
  const fs::path model = fs::path(UMF_SOURCE_DIR) / "models/umf-small";
  if (!fs::exists(model / "flows.safetensors")) GTEST_SKIP() << "no bundled flows";
  ServeChild serve({"--model", model.string()}, dir);
  ASSERT_FALSE(serve.endpoints.pub.empty());
  const std::string client = " --pub " + serve.endpoints.pub + " --ctl " + serve.endpoints.ctl;
  const test::RunResult r = run_umf("subscribe" + client +
                                        " --generate \"two people bow to each other\" --people 2 "
                                        "--seed 3 --record " + (dir / "gen.npz").string(),
                                    dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("generated scene 'generated_1'"), std::string::npos) << r.err;
  const Scene got = scene_read(dir / "gen.npz");
  EXPECT_EQ(got.num_people(), 2);
  EXPECT_EQ(got.num_frames(), 121);  // the model's 4 s window at 30 fps

  ServeChild none({"--model", "none"}, dir);
  const test::RunResult refused =
      run_umf("subscribe --pub " + none.endpoints.pub + " --ctl " + none.endpoints.ctl +
                  " --generate hello",
              dir);
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("this server has no text-to-motion model"), std::string::npos)
      << refused.err;
}

TEST(ServeProcessErrors, BadInputIsAOneLineError) {
  const fs::path dir = test::scratch_dir();
  struct Case {
    std::string args, error;
  };
  const std::vector<Case> cases = {
      {"serve --pub 'tcp://127.0.0.1:*' --ctl 'tcp://127.0.0.1:*' " + (dir / "missing.npz").string(),
       "missing.npz"},
      {"serve --pub nonsense://x --ctl 'tcp://127.0.0.1:*'", "serve: nonsense://x: cannot bind"},
      {"subscribe --record x.npz", "--record x.npz: needs --scene ID"},
      {"subscribe --play", "--play: needs --scene ID"},
      {"subscribe --pub tcp://127.0.0.1:1 --scene s --timeout 0.3", "no header of scene 's'"},
  };
  for (const Case& c : cases) {
    const test::RunResult r = run_umf(c.args, dir);
    EXPECT_EQ(r.exit_code, 1) << c.args;
    EXPECT_NE(r.err.find(c.error), std::string::npos) << c.args << " -> " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "x.npz"));
}

}  // namespace
}  // namespace umf::bridge
