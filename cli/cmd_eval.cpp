// `umf eval responses --data CORPUS [--split test] [--model DIR] [--seeds 1,2,3] [--caption T]
// [--response-steps 10] [--solver euler] [--response-cfg W] [--json FILE]`: S-Flow checked on
// known data (generator/include/umf/generator/response_eval.h): every responder of the split's
// multi-person windows sampled from the true persons before it, its placement against the data's.
#include <cstdio>
#include <memory>
#include <sstream>

#include "cli_util.h"
#include "commands.h"
#include "model_util.h"
#include "umf/generator/flow/flow_data.h"
#include "umf/generator/response_eval.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"

namespace umf::cli {
namespace {

struct EvalResponsesOptions {
  std::string data, split = "test", model, vocab, seeds = "1", solver = "euler", json, caption;
  int response_steps = flow::SamplerBudget{}.response_steps, max_responders = 3;
  double response_cfg = flow::SamplerBudget{}.response_cfg;
};

std::vector<uint64_t> parse_seeds(const std::string& text) {
  std::vector<uint64_t> seeds;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    size_t used = 0;
    uint64_t seed = 0;
    try {
      seed = std::stoull(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || item[0] == '-')
      throw Error("--seeds '" + text + "': expected comma-separated non-negative integers");
    seeds.push_back(seed);
  }
  if (seeds.empty()) throw Error("--seeds '" + text + "': no seed given");
  return seeds;
}

nlohmann::json figures_json(const gen::ResponseEvalFigures& f) {
  return {{"windows", f.windows},
          {"responders", f.responders},
          {"closest_data_m", f.closest_data_m},
          {"closest_model_m", f.closest_model_m},
          {"closest_error_m", f.closest_error_m},
          {"overlap_data", f.overlap_data},
          {"overlap_model", f.overlap_model},
          {"latent_rmse", f.latent_rmse},
          {"latent_spread", f.latent_spread}};
}

int run_eval_responses(const EvalResponsesOptions& o) {
  gen::ResponseEvalOptions options;
  options.seeds = parse_seeds(o.seeds);
  options.max_responders = o.max_responders;
  options.caption_contains = o.caption;
  options.budget.response_steps = o.response_steps;
  options.budget.solver = flow::parse_solver(o.solver, "--solver");
  options.budget.response_cfg = static_cast<float>(o.response_cfg);
  const std::unique_ptr<const LoadedModel> model = load_model(o.model, o.vocab);
  const flow::LatentSet set = flow::encode_latent_set(model->vae, o.data, o.split, false,
                                                      model->flows.config.train.hold_short_clips);
  const gen::ResponseEvalFigures f =
      gen::evaluate_responses(model->vae, model->flows, model->vocab, set, options);
  std::printf(
      "%d responders of %d multi-person windows%s (%s split of %s), %zu seed(s), S-Flow "
      "%d %s steps at guidance %g:\n",
      f.responders / static_cast<int>(options.seeds.size()), f.windows,
      o.caption.empty() ? "" : (" captioned '" + o.caption + "'").c_str(), o.split.c_str(),
      o.data.c_str(), options.seeds.size(), o.response_steps, o.solver.c_str(), o.response_cfg);
  std::printf(
      "  closest approach to a person before it: data %.2f m, sampled %.2f m, "
      "|sampled - data| %.2f m\n",
      f.closest_data_m, f.closest_model_m, f.closest_error_m);
  std::printf("  closer than %.1f m (bodies overlapping): data %.0f %%, sampled %.0f %%\n",
              gen::kOverlapPelvis_m, 100 * f.overlap_data, 100 * f.overlap_model);
  std::printf("  latent RMS error %.3f (the data responders' own spread: %.3f)\n", f.latent_rmse,
              f.latent_spread);
  if (!o.json.empty()) {
    make_parent_dirs(o.json);
    write_file_atomic(o.json, figures_json(f).dump(2) + "\n");
    std::printf("wrote %s\n", o.json.c_str());
  }
  return kExitOk;
}

}  // namespace

void register_eval(Registry& registry) {
  CLI::App* group =
      registry.add_group(registry.app(), "eval", "Check a trained model on known data");
  auto o = std::make_shared<EvalResponsesOptions>();
  CLI::App* cmd = registry.add(
      *group, "responses",
      "S-Flow on a corpus split: each responder sampled from the true persons before it, its "
      "placement against the data's",
      [o] { return run_eval_responses(*o); });
  cmd->add_option("--data", o->data, "Corpus folder (umf corpus build)")->required();
  cmd->add_option("--split", o->split, "Split: train, val or test")->default_val("test");
  cmd->add_option("--model", o->model,
                  "Model folder with vae.safetensors and flows.safetensors (default the bundled "
                  "models/umf-small)");
  cmd->add_option("--vocab", o->vocab,
                  "Word vectors (default the bundled models/vocab/wink-sg100d-30k.vocab)");
  cmd->add_option("--seeds", o->seeds, "Comma-separated seeds: one sample per responder each")
      ->default_val("1");
  cmd->add_option("--max-responders", o->max_responders,
                  "Responders per window (the second person, the third, ...)")
      ->default_val(3)
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--response-steps", o->response_steps, "S-Flow steps per responder")
      ->default_val(flow::SamplerBudget{}.response_steps)
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--solver", o->solver, "euler or rk4")->default_val("euler");
  cmd->add_option("--response-cfg", o->response_cfg, "S-Flow's classifier-free guidance scale")
      ->default_val(flow::SamplerBudget{}.response_cfg)
      ->check(CLI::Range(0.0, 100.0));
  cmd->add_option("--caption", o->caption,
                  "Only clips with a caption containing this text (e.g. \"side by side\"), "
                  "sampled with that caption");
  cmd->add_option("--json", o->json, "Write the figures as JSON");
}

}  // namespace umf::cli
