// `umf train vae --data DIR --config CONF --out DIR [--resume] [--epochs E] [--max-minutes M]`:
// trains the UMF motion VAE (generator/include/umf/generator/vae/vae_train.h), and
// `umf vae roundtrip SCENE.npz [--model FILE|DIR] [--input-limit S] --out REC.npz`: encodes and
// decodes every person of a scene and prints the reconstruction error.
#include <omp.h>

#include <cstdio>
#include <memory>
#include <optional>

#include "cli_util.h"
#include "commands.h"
#include "model_util.h"
#include "umf/generator/vae/vae_roundtrip.h"
#include "umf/generator/vae/vae_train.h"
#include "umf/motion/error.h"
#include "umf/motion/scene_io.h"

namespace umf::cli {
namespace {

namespace fs = std::filesystem;

struct TrainVaeOptions {
  std::string data, config = "umf-small", out, init;
  bool resume = false, quiet = false;
  int epochs = 0, threads = 0, eval_sequences = 64;
  double max_minutes = 0;
};

struct RoundtripOptions {
  std::string in, model, out;
  float input_limit_std = vae::RoundtripOptions{}.input_limit_std;
};

// --model names the VAE file or a model folder holding vae.safetensors (as `umf generate`'s).
fs::path vae_model_path(const std::string& model) {
  if (model.empty()) return bundled_model_path(std::string("umf-small/") + kVaeFile);
  if (fs::is_directory(model)) return fs::path(model) / kVaeFile;
  return model;
}

int run_train_vae(const TrainVaeOptions& o) {
  if (o.threads > 0) omp_set_num_threads(o.threads);
  vae::VaeTrainOptions options;
  options.data = o.data;
  options.out = o.out;
  options.config = vae::read_vae_config(config_path(o.config));
  if (o.epochs > 0) options.config.train.epochs = o.epochs;
  options.resume = o.resume;
  if (!o.init.empty()) options.init = vae_model_path(o.init);
  options.max_minutes = o.max_minutes;
  options.eval_sequences = o.eval_sequences;
  std::printf("training %s on %s into %s%s%s\n", vae::vae_config_summary(options.config).c_str(),
              o.data.c_str(), o.out.c_str(), o.resume ? " (resuming)" : "",
              o.resume || o.init.empty() ? "" : (" from " + options.init.string()).c_str());
  std::fflush(stdout);
  std::optional<ProgressBar> bar;  // one per epoch
  vae::VaeTrainCallbacks callbacks;
  callbacks.on_step = [&](int, int64_t batch, int64_t batches, double) {
    if (!bar) bar.emplace("batches", 4, o.quiet);
    bar->update(batch, batches);
  };
  callbacks.on_epoch = [&](const vae::VaeEpochReport& r) {
    bar.reset();
    std::printf(
        "epoch %d/%d: loss %.4f (reconstruction %.4f, kl %.2e, position %.2e, trajectory %.2e, "
        "velocity "
        "%.2e, bones %.2e, feet %.2e), gradient norm %.3g, lr %.2e, validation %.1f mm, %.0f s\n",
        r.epoch, r.epochs, r.loss.total, r.loss.reconstruction, r.loss.kl, r.loss.position,
        r.loss.trajectory, r.loss.velocity, r.loss.bone_length, r.loss.foot_contact, r.grad_norm,
        r.lr, r.val_mpjpe_mm, r.seconds);
    std::fflush(stdout);
  };
  const vae::VaeTrainResult result = vae::train_vae(options, callbacks);
  std::printf("%s after %d of %d epochs; model in %s\n",
              result.complete ? "finished" : "stopped (resume with --resume)", result.epochs_done,
              options.config.train.epochs, (fs::path(o.out) / "vae.safetensors").c_str());
  return kExitOk;
}

int run_roundtrip(const RoundtripOptions& o) {
  const fs::path model_path = vae_model_path(o.model);
  const vae::VaeModel model = vae::load_vae_model(model_path);
  const Scene scene = scene_read(o.in);
  const vae::RoundtripResult r = vae::vae_roundtrip(model, scene, {o.input_limit_std});
  for (size_t n = 0; n < r.person_error_mm.size(); ++n)
    std::printf("person %zu: mean joint position error %.1f mm\n", n, r.person_error_mm[n]);
  std::printf("reconstruction error %.1f mm (%s, %d person(s), %lld frames at %g fps)\n",
              r.error_mm, vae::vae_config_summary(model.config).c_str(), scene.num_people(),
              static_cast<long long>(scene.num_frames()), scene.fps());
  Scene out = r.scene;
  out.extra_meta["vae_roundtrip"] = {{"model", model_path.string()},
                                     {"input_limit_std", o.input_limit_std},
                                     {"error_mm", r.error_mm},
                                     {"person_error_mm", r.person_error_mm}};
  write_scene_and_report(o.out, out);
  return kExitOk;
}

}  // namespace

void register_vae(Registry& registry) {
  auto t = std::make_shared<TrainVaeOptions>();
  CLI::App* train = registry.add_group(registry.app(), "train", "Train UMF's networks");
  CLI::App* vae_cmd = registry.add(*train, "vae", "Train the motion VAE (resumable, per epoch)",
                                   [t] { return run_train_vae(*t); });
  vae_cmd->add_option("--data", t->data, "Dataset folder (umf corpus, HumanML3D or InterHuman)")
      ->required()
      ->check(CLI::ExistingDirectory);
  vae_cmd
      ->add_option("--config", t->config,
                   "Config file, or a bundled config's name (umf-small, umf-paper, "
                   "umf-release, ablation-single-token, ablation-no-adapter)")
      ->default_val("umf-small");
  vae_cmd->add_option("--out", t->out, "Output folder (model, checkpoint, log)")->required();
  vae_cmd->add_flag("--resume", t->resume, "Continue the run in --out from its checkpoint");
  vae_cmd
      ->add_option("--init", t->init,
                   "Start from this trained VAE (file or model folder): its weights and feature "
                   "statistics, the config's training settings (fine-tuning)")
      ->check(CLI::ExistingPath);
  vae_cmd->add_option("--epochs", t->epochs, "Total epochs (default the config's)")
      ->check(CLI::Range(1, 100000));
  vae_cmd
      ->add_option("--max-minutes", t->max_minutes,
                   "Stop after the epoch in which this many minutes passed (resume later)")
      ->check(CLI::Range(0.0, 1e6));
  vae_cmd
      ->add_option("--eval-sequences", t->eval_sequences,
                   "Validation sequences for the per-epoch error (0: none)")
      ->default_val(64)
      ->check(CLI::Range(0, 1000000));
  vae_cmd->add_option("--threads", t->threads, "OpenMP threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
  vae_cmd->add_flag("--quiet", t->quiet, "No progress bar");

  auto r = std::make_shared<RoundtripOptions>();
  CLI::App* group = registry.add_group(registry.app(), "vae", "Use a trained motion VAE");
  CLI::App* roundtrip =
      registry.add(*group, "roundtrip",
                   "Encode and decode every person of a scene; print the reconstruction error",
                   [r] { return run_roundtrip(*r); });
  roundtrip->add_option("scene", r->in, "Scene file (.npz)")->required();
  roundtrip->add_option("--model", r->model,
                        "VAE model file, or a model folder with vae.safetensors (default the "
                        "bundled models/umf-small)");
  roundtrip
      ->add_option("--input-limit", r->input_limit_std,
                   "Clamp the normalised input features to +-this many standard deviations "
                   "of the training data before encoding (0: no clamp)")
      ->check(CLI::Range(0.0f, 1e6f))
      ->capture_default_str();
  roundtrip->add_option("--out", r->out, "Reconstructed scene (.npz)")->required();
}

}  // namespace umf::cli
