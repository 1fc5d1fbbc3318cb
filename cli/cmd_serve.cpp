// `umf serve [--pub EP] [--ctl EP] [--curve DIR] [FILE...]`: the bridge server
// (bridge/include/umf/bridge/server.h, docs/PROTOCOL.md), and `umf keys generate DIR`, the
// CurveZMQ key folder it reads with --curve.
//
// serve prints the bound endpoints on its first line ("umf serve: data on tcp://127.0.0.1:5556,
// control on tcp://127.0.0.1:5555"; a "*" port comes back resolved, which is how tests and
// scripts find ephemeral ports), then one line per loaded scene, and runs until SIGINT or
// SIGTERM; it then publishes umf.end for running playbacks and exits 0 within the linger time.
#include <csignal>
#include <cstdio>
#include <memory>
#include <set>

#include "commands.h"
#include "model_util.h"
#include "umf/bridge/keys.h"
#include "umf/bridge/protocol.h"
#include "umf/bridge/server.h"
#include "umf/motion/error.h"

namespace umf::cli {
namespace {

namespace fs = std::filesystem;

struct ServeCommandOptions {
  std::string pub = bridge::kDefaultPubEndpoint;
  std::string ctl = bridge::kDefaultCtlEndpoint;
  std::string curve;
  double heartbeat_s = 1.0;
  int hwm = bridge::ServerOptions{}.send_hwm;
  std::vector<std::string> files;
  std::string model;  // "" = the bundled one when present; "none" = no generate
  std::string vocab;
};

std::atomic<bridge::Server*> g_server{nullptr};

extern "C" void stop_on_signal(int) {
  if (bridge::Server* server = g_server.load()) server->stop();  // stop() only stores a flag
}

void install_signal_handlers() {
  struct sigaction action = {};
  action.sa_handler = stop_on_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

// Ids from the file names, made unique in the order given (walk, walk_2, ...).
std::vector<std::string> ids_of(const std::vector<std::string>& files) {
  std::vector<std::string> ids;
  std::set<std::string> taken;
  for (const std::string& file : files) {
    const std::string base = bridge::scene_id_from_path(file);
    std::string id = base;
    for (int k = 2; taken.count(id); ++k) {
      const std::string suffix = "_" + std::to_string(k);
      id = base.substr(0, bridge::kMaxSceneIdLength - suffix.size()) + suffix;
    }
    taken.insert(id);
    ids.push_back(id);
  }
  return ids;
}

// The `generate` command's model: the scene for a request (joints; people default 2, the model's
// longest duration, seed 1).
std::function<Scene(const bridge::ControlRequest&)> generator_of(const ServeCommandOptions& o,
                                                                 std::string& described) {
  if (o.model == "none") return {};
  std::filesystem::path dir = o.model;
  if (dir.empty()) {
    try {
      dir = bundled_model_dir();
    } catch (const Error&) {
      return {};  // no bundled model: generate answers that none is available
    }
  }
  std::shared_ptr<const LoadedModel> model = load_model(dir, o.vocab);
  described = "generate with " + model->dir.string() + " (" +
              flow::flow_config_summary(model->flows.config) + ")";
  return [model](const bridge::ControlRequest& r) {
    gen::GenerateOptions g;
    g.text = r.text;
    g.people = r.people.value_or(2);
    g.seed = r.seed.value_or(1);
    g.seconds = r.duration_s.value_or(0.0);
    return generate_with(*model, g);
  };
}

int run_serve(const ServeCommandOptions& o) {
  bridge::ServerOptions options;
  std::string generator;
  options.generate = generator_of(o, generator);
  options.pub_endpoint = o.pub;
  options.ctl_endpoint = o.ctl;
  options.heartbeat_s = o.heartbeat_s;
  options.send_hwm = o.hwm;
  if (!o.curve.empty()) options.curve = bridge::read_server_keys(o.curve);
  bridge::Server server(std::move(options));
  const std::vector<std::string> ids = ids_of(o.files);
  std::vector<std::string> lines;
  for (size_t i = 0; i < o.files.size(); ++i) {
    server.load_file(o.files[i], ids[i]);
    lines.push_back("  scene '" + ids[i] + "' from " + o.files[i]);
    for (const std::string& name : server.header_of(ids[i])->not_streamed)
      std::fprintf(stderr,
                   "warning: %s: array '%s' is not streamed (only float32 arrays of shape (N, T, "
                   "...) are); recordings will lack it\n",
                   o.files[i].c_str(), name.c_str());
  }
  std::printf("umf serve: data on %s, control on %s%s\n", server.pub_endpoint().c_str(),
              server.ctl_endpoint().c_str(), o.curve.empty() ? "" : " (CurveZMQ)");
  for (const std::string& line : lines) std::printf("%s\n", line.c_str());
  if (!generator.empty()) std::printf("  %s\n", generator.c_str());
  std::printf("ready; Ctrl-C stops\n");
  std::fflush(stdout);
  g_server.store(&server);
  install_signal_handlers();
  server.run();
  g_server.store(nullptr);
  const bridge::ServerCounters c = server.counters();
  std::fprintf(stderr,
               "umf serve: stopped after %llu frame messages, %llu requests (%llu answered with "
               "an error), %llu dropped\n",
               static_cast<unsigned long long>(c.frames_sent),
               static_cast<unsigned long long>(c.requests),
               static_cast<unsigned long long>(c.request_errors),
               static_cast<unsigned long long>(c.dropped_messages));
  return kExitOk;
}

int run_keys_generate(const std::string& dir) {
  bridge::write_curve_keys(dir);
  const fs::path d(dir);
  std::printf("wrote %s, %s (server) and %s, %s (client); secret keys are mode 0600\n",
              (d / "server.pub").c_str(), (d / "server.key").c_str(), (d / "client.pub").c_str(),
              (d / "client.key").c_str());
  std::printf("umf serve --curve %s uses the server pair and accepts only client.pub; give the "
              "client server.pub, client.pub and client.key\n",
              dir.c_str());
  return kExitOk;
}

}  // namespace

void register_serve(Registry& registry) {
  auto o = std::make_shared<ServeCommandOptions>();
  CLI::App* cmd = registry.add(registry.app(), "serve",
                               "Stream scenes to subscribers over ZeroMQ and take control "
                               "requests (docs/PROTOCOL.md)",
                               [o] { return run_serve(*o); });
  cmd->add_option("files", o->files, "Scene files (.npz) to load; ids from the file names");
  cmd->add_option("--pub", o->pub, "Data endpoint to bind (XPUB)")
      ->default_val(bridge::kDefaultPubEndpoint);
  cmd->add_option("--ctl", o->ctl, "Control endpoint to bind (ROUTER)")
      ->default_val(bridge::kDefaultCtlEndpoint);
  cmd->add_option("--curve", o->curve,
                  "CurveZMQ key folder (umf keys generate): encrypt both sockets, accept only "
                  "its client.pub")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--heartbeat", o->heartbeat_s, "Seconds between umf.status messages (0: none)")
      ->default_val(1.0)
      ->check(CLI::Range(0.0, 3600.0));
  cmd->add_option("--model", o->model,
                  "Model folder for the generate command (default the bundled models/umf-small "
                  "when present; none: no generate)");
  cmd->add_option("--vocab", o->vocab, "Word vectors for --model (default the bundled ones)");
  cmd->add_option("--hwm", o->hwm,
                  "Messages queued per subscriber before it loses messages (ZMQ_SNDHWM)")
      ->check(CLI::Range(1, 10000000));

  auto dir = std::make_shared<std::string>();
  CLI::App* keys = registry.add_group(registry.app(), "keys", "CurveZMQ keys for umf serve");
  CLI::App* gen = registry.add(*keys, "generate",
                               "Write a server and a client key pair into DIR (never overwrites)",
                               [dir] { return run_keys_generate(*dir); });
  gen->add_option("dir", *dir, "Folder for server.pub, server.key, client.pub, client.key")
      ->required();
}

}  // namespace umf::cli
