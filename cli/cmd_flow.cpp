// `umf train pflow | sflow | all` (generator/include/umf/generator/flow/flow_trainer.h) and
// `umf generate --text "..." --people N ... --out scene.npz` (generator/include/umf/generator/
// generate.h): UMF's flows, trained on the frozen VAE's latents, and text to N people's motion.
//
// A model folder holds vae.safetensors and flows.safetensors (the bundled one: models/umf-small).
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>

#include "cli_util.h"
#include "commands.h"
#include "model_util.h"
#include "umf/generator/flow/flow_trainer.h"
#include "umf/generator/generate.h"
#include "umf/generator/vae/vae_train.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"

namespace umf::cli {
namespace {

namespace fs = std::filesystem;

struct TrainFlowOptions {
  std::string data, config, out, vae, flows, vocab, init;
  bool resume = false, quiet = false;
  int epochs = 0, threads = 0;
  double max_minutes = 0;
};

struct GenerateCliOptions {
  std::string text, model, vocab, out, solver = "euler";
  int people = 2, prior_steps = 50, response_steps = 10;
  int response_candidates = gen::GenerateOptions{}.response_candidates;
  uint64_t seed = 1;
  double seconds = 0, cfg = 3, stage_ratio = flow::SamplerBudget{}.stage_ratio;
  double response_cfg = flow::SamplerBudget{}.response_cfg;
  bool no_foot_lock = false, no_ground = false;
};

void print_flow_epoch(const flow::FlowEpochReport& r) {
  if (r.stage == flow::FlowStage::kPrior)
    std::printf("pflow epoch %d/%d: loss %.4f, gradient norm %.3g, lr %.2e, validation %.4f, %.0f s\n",
                r.epoch, r.epochs, r.loss, r.grad_norm, r.lr, r.val_loss, r.seconds);
  else
    std::printf("sflow epoch %d/%d: loss %.4f (reaction %.4f, context %.4f), gradient norm %.3g, "
                "lr %.2e, validation %.4f, %.0f s\n",
                r.epoch, r.epochs, r.loss, r.reaction, r.context, r.grad_norm, r.lr, r.val_loss,
                r.seconds);
  std::fflush(stdout);
}

// One flow stage with a progress bar; true when it finished all its epochs.
bool run_flow_stage(const flow::FlowTrainOptions& options, bool quiet) {
  std::printf(
      "training %s of %s on %s into %s%s%s\n", flow::flow_stage_name(options.stage),
      flow::flow_config_summary(options.config).c_str(), options.data.c_str(), options.out.c_str(),
      options.resume ? " (resuming)" : "",
      options.resume || options.init.empty() ? "" : (" from " + options.init.string()).c_str());
  std::fflush(stdout);
  std::optional<ProgressBar> bar;
  flow::FlowTrainCallbacks callbacks;
  callbacks.on_data = [](const flow::LatentSet& set) {
    std::printf(
        "latents: %zu windows of %d frames from %lld clips (%lld shorter than a window "
        "left out, %lld held at their last frame to fill one), mirrored included\n",
        set.windows.size(), set.frames, static_cast<long long>(set.clips),
        static_cast<long long>(set.short_clips), static_cast<long long>(set.held_clips));
    std::fflush(stdout);
  };
  callbacks.on_step = [&](int, int64_t batch, int64_t batches, double) {
    if (!bar) bar.emplace("batches", 4, quiet);
    bar->update(batch, batches);
  };
  callbacks.on_epoch = [&](const flow::FlowEpochReport& r) {
    bar.reset();
    print_flow_epoch(r);
  };
  const flow::FlowTrainResult result = flow::train_flow(options, callbacks);
  std::printf("%s: %s after %d of %d epochs; flows in %s\n", flow::flow_stage_name(options.stage),
              result.complete ? "finished" : "stopped (resume with --resume)", result.epochs_done,
              options.stage == flow::FlowStage::kPrior ? options.config.train.epochs
                                                       : options.config.train.response_epochs,
              (options.out / kFlowsFile).c_str());
  return result.complete;
}

flow::FlowTrainOptions flow_options(const TrainFlowOptions& o, flow::FlowStage stage) {
  flow::FlowTrainOptions options;
  options.stage = stage;
  options.data = o.data;
  options.out = o.out;
  options.vae = o.vae;
  options.vocab = vocab_path(o.vocab);
  options.prior_flows = o.flows;
  options.resume = o.resume;
  options.init = o.init;
  options.max_minutes = o.max_minutes;
  // no --config (S-Flow only: P-Flow's defaults to umf-small): the P-Flow run's own
  options.config = o.config.empty() ? flow::load_flow_model(o.flows).config
                                    : flow::read_flow_config(config_path(o.config, "flows/"));
  if (o.epochs > 0)
    (stage == flow::FlowStage::kPrior ? options.config.train.epochs
                                      : options.config.train.response_epochs) = o.epochs;
  return options;
}

int run_train_flow(const TrainFlowOptions& o, flow::FlowStage stage) {
  if (o.threads > 0) omp_set_num_threads(o.threads);
  run_flow_stage(flow_options(o, stage), o.quiet);
  return kExitOk;
}

// Copies a finished stage's output into the model folder (atomically).
void publish(const fs::path& from, const fs::path& to) {
  write_file_atomic(to, read_file_bytes(from));
}

// `umf train all`: the VAE, P-Flow and S-Flow in turn into OUT/vae, OUT/pflow, OUT/sflow, then
// OUT/vae.safetensors and OUT/flows.safetensors (a model folder). --resume continues each
// unfinished stage from its checkpoint and skips the finished ones; --max-minutes is shared.
int run_train_all(const TrainFlowOptions& o) {
  if (o.threads > 0) omp_set_num_threads(o.threads);
  const auto started = std::chrono::steady_clock::now();
  const auto minutes_left = [&]() -> double {
    if (o.max_minutes <= 0) return 0;
    const double used =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() / 60;
    // never 0 (no limit): a stage started with the time used up runs one epoch and stops (a
    // floor of 1e-3 minutes let a fast stage run every epoch in its 60 ms)
    return std::max(1e-12, o.max_minutes - used);
  };
  // a bundled name (configs/NAME.json, configs/flows/NAME.json) or a folder (vae.json, flows.json)
  const std::string name = o.config.empty() ? "umf-small" : o.config;
  const bool folder = fs::is_directory(name);
  const fs::path vae_config = folder ? fs::path(name) / "vae.json" : config_path(name);
  const std::string flow_config = folder ? (fs::path(name) / "flows.json").string() : name;
  const fs::path out = o.out;
  const auto stopped = [] {
    std::printf("stopped: run again with --resume to continue\n");
    return kExitOk;
  };

  vae::VaeTrainOptions v;
  v.data = o.data;
  v.out = out / "vae";
  v.config = vae::read_vae_config(vae_config);
  v.resume = o.resume && fs::exists(v.out / "checkpoint.safetensors");
  v.max_minutes = minutes_left();
  std::printf("training the VAE %s into %s%s\n", vae::vae_config_summary(v.config).c_str(),
              v.out.c_str(), v.resume ? " (resuming)" : "");
  std::fflush(stdout);
  vae::VaeTrainCallbacks vae_callbacks;
  vae_callbacks.on_epoch = [](const vae::VaeEpochReport& r) {
    std::printf("vae epoch %d/%d: loss %.4f, validation %.1f mm, %.0f s\n", r.epoch, r.epochs,
                r.loss.total, r.val_mpjpe_mm, r.seconds);
    std::fflush(stdout);
  };
  if (!vae::train_vae(v, vae_callbacks).complete) return stopped();
  publish(v.out / kVaeFile, out / kVaeFile);

  TrainFlowOptions f = o;
  f.config = flow_config;
  f.vae = (out / kVaeFile).string();
  f.out = (out / "pflow").string();
  f.resume = o.resume && fs::exists(fs::path(f.out) / "checkpoint.safetensors");
  f.max_minutes = minutes_left();
  if (!run_flow_stage(flow_options(f, flow::FlowStage::kPrior), o.quiet)) return stopped();

  f.flows = (out / "pflow" / kFlowsFile).string();
  f.out = (out / "sflow").string();
  f.resume = o.resume && fs::exists(fs::path(f.out) / "checkpoint.safetensors");
  f.max_minutes = minutes_left();
  if (!run_flow_stage(flow_options(f, flow::FlowStage::kResponse), o.quiet)) return stopped();
  publish(out / "sflow" / kFlowsFile, out / kFlowsFile);
  std::printf("model folder: %s (%s, %s)\n", out.c_str(), kVaeFile, kFlowsFile);
  return kExitOk;
}

int run_generate(const GenerateCliOptions& o) {
  const std::unique_ptr<const LoadedModel> model = load_model(o.model, o.vocab);
  gen::GenerateOptions g;
  g.text = o.text;
  g.people = o.people;
  g.seed = o.seed;
  g.seconds = o.seconds;
  g.budget.prior_steps = o.prior_steps;
  g.budget.stage_ratio = o.stage_ratio;
  g.budget.response_steps = o.response_steps;
  g.budget.solver = flow::parse_solver(o.solver, "--solver");
  g.budget.cfg = static_cast<float>(o.cfg);
  g.budget.response_cfg = static_cast<float>(o.response_cfg);
  g.response_candidates = o.response_candidates;
  g.foot_lock = !o.no_foot_lock;
  g.ground = !o.no_ground;
  gen::GenerateStats stats;
  const auto start = std::chrono::steady_clock::now();
  const Scene scene = generate_with(*model, g, &stats);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("generated %d person(s), %lld frames at %g fps from \"%s\" in %.2f s (seed %llu, "
              "%d P-Flow + %d S-Flow evaluations, %.1f GFLOP)\n",
              scene.num_people(), static_cast<long long>(scene.num_frames()), scene.fps(),
              o.text.c_str(), seconds, static_cast<unsigned long long>(o.seed),
              stats.counts.prior_evaluations, stats.counts.response_evaluations, stats.flops / 1e9);
  write_scene_and_report(o.out, scene);
  return kExitOk;
}

void add_train_options(CLI::App* cmd, TrainFlowOptions& t) {
  cmd->add_option("--data", t.data, "Dataset folder (umf corpus, HumanML3D or InterHuman)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", t.out, "Output folder (flows, checkpoint, log)")->required();
  cmd->add_option("--vocab", t.vocab,
                  "Word vectors (default the bundled models/vocab/wink-sg100d-30k.vocab)");
  cmd->add_flag("--resume", t.resume, "Continue the run in --out from its checkpoint");
  cmd->add_option("--epochs", t.epochs, "Total epochs (default the config's)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--max-minutes", t.max_minutes,
                  "Stop after the epoch in which this many minutes passed (resume later)")
      ->check(CLI::Range(0.0, 1e6));
  cmd->add_option("--threads", t.threads, "OpenMP threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
  cmd->add_flag("--quiet", t.quiet, "No progress bar");
}

}  // namespace

void register_flow(Registry& registry) {
  CLI::App* train = registry.app().get_subcommand("train");
  const char* flow_configs =
      "Flow config file, or a bundled config's name (models/configs/flows: umf-small, umf-paper, "
      "umf-release, ablation-no-pyramid, ablation-no-context-path, ablation-no-context-adapter, "
      "ablation-shared-backbone)";

  auto p = std::make_shared<TrainFlowOptions>();
  CLI::App* pflow = registry.add(*train, "pflow", "Train P-Flow on a frozen VAE's latents",
                                 [p] { return run_train_flow(*p, flow::FlowStage::kPrior); });
  add_train_options(pflow, *p);
  pflow->add_option("--config", p->config, flow_configs)->default_val("umf-small");
  pflow->add_option("--vae", p->vae, "The frozen VAE (model file)")->required()->check(CLI::ExistingFile);
  pflow
      ->add_option("--init", p->init,
                   "Start from this flows file's P-Flow (fine-tuning, e.g. on a fine-tuned VAE's "
                   "latents; the same network as --config)")
      ->check(CLI::ExistingFile);

  auto s = std::make_shared<TrainFlowOptions>();
  CLI::App* sflow =
      registry.add(*train, "sflow", "Train S-Flow and its Context Adapter (P-Flow kept as trained)",
                   [s] { return run_train_flow(*s, flow::FlowStage::kResponse); });
  add_train_options(sflow, *s);
  sflow->add_option("--config", s->config,
                    std::string(flow_configs) + "; default: the P-Flow file's own");
  sflow->add_option("--vae", s->vae, "The frozen VAE the P-Flow was trained on")
      ->required()
      ->check(CLI::ExistingFile);
  sflow->add_option("--flows", s->flows, "The P-Flow run's flows.safetensors")
      ->required()
      ->check(CLI::ExistingFile);
  sflow
      ->add_option("--init", s->init,
                   "Start S-Flow and its Context Adapter from this flows file's (fine-tuning; "
                   "the same network)")
      ->check(CLI::ExistingFile);

  auto a = std::make_shared<TrainFlowOptions>();
  CLI::App* all = registry.add(*train, "all",
                               "Train the VAE, P-Flow and S-Flow into one model folder (resumable)",
                               [a] { return run_train_all(*a); });
  add_train_options(all, *a);
  all->add_option("--config", a->config,
                  "Bundled config name (models/configs/NAME.json for the VAE and "
                  "models/configs/flows/NAME.json for the flows), or a folder holding vae.json "
                  "and flows.json")
      ->default_val("umf-small");

  auto g = std::make_shared<GenerateCliOptions>();
  CLI::App* generate = registry.add(registry.app(), "generate",
                                    "Text to N people's motion with a trained UMF model",
                                    [g] { return run_generate(*g); });
  generate->add_option("--text", g->text, "The prompt")->required();
  generate->add_option("--people", g->people, "Number of people N")->default_val(2)->check(CLI::Range(1, 1024));
  generate->add_option("--seed", g->seed, "Random seed (the same seed gives the same scene)")->default_val(1);
  generate->add_option("--seconds", g->seconds, "Duration (default the model's longest)")
      ->check(CLI::Range(0.0, 1e6));
  generate->add_option("--prior-steps", g->prior_steps, "P-Flow steps over all pyramid stages")
      ->default_val(50)
      ->check(CLI::Range(1, 100000));
  generate
      ->add_option("--stage-ratio", g->stage_ratio,
                   "P-Flow steps of a pyramid stage over those of the next finer one")
      ->default_val(flow::SamplerBudget{}.stage_ratio)
      ->check(CLI::Range(1.0, 1e6));
  generate->add_option("--response-steps", g->response_steps, "S-Flow steps per further person")
      ->default_val(10)
      ->check(CLI::Range(1, 100000));
  generate
      ->add_option("--response-candidates", g->response_candidates,
                   "S-Flow samples per further person, at most: the first that keeps 0.3 m "
                   "from everyone before it is taken, else the one that comes least close")
      ->default_val(gen::GenerateOptions{}.response_candidates)
      ->check(CLI::Range(1, 1000));
  generate->add_option("--solver", g->solver, "euler or rk4")->default_val("euler");
  generate
      ->add_option("--cfg", g->cfg, "P-Flow's classifier-free guidance scale w (the first person)")
      ->default_val(3.0)
      ->check(CLI::Range(0.0, 100.0));
  generate
      ->add_option("--response-cfg", g->response_cfg,
                   "S-Flow's classifier-free guidance scale (every further person)")
      ->default_val(flow::SamplerBudget{}.response_cfg)
      ->check(CLI::Range(0.0, 100.0));
  generate->add_flag("--no-ground", g->no_ground,
                     "Keep each person's decoded height (by default its lowest joint over the "
                     "motion is put 3.5 cm up, where the training clips' toe bases stand)");
  generate->add_flag("--no-foot-lock", g->no_foot_lock,
                     "Keep the decoded feet as they are (by default a planted foot is held "
                     "still on the floor, a moving one lifted clear of it, the knees re-solved, "
                     "and a person hovering longer than 0.5 s brought down)");
  generate->add_option("--model", g->model,
                       "Model folder with vae.safetensors and flows.safetensors (default the "
                       "bundled models/umf-small)");
  generate->add_option("--vocab", g->vocab,
                       "Word vectors (default the bundled models/vocab/wink-sg100d-30k.vocab)");
  generate->add_option("--out", g->out, "Scene file to write (.npz)")->required();
}

}  // namespace umf::cli
