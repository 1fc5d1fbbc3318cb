// Loading model folders (model_util.h).
#include "model_util.h"

#include "cli_util.h"

namespace umf::cli {

std::filesystem::path bundled_model_dir() {
  return bundled_model_path(std::string("umf-small/") + kFlowsFile).parent_path();
}

std::unique_ptr<const LoadedModel> load_model(const std::filesystem::path& dir,
                                              const std::string& vocab) {
  auto m = std::make_unique<LoadedModel>();
  m->dir = dir.empty() ? bundled_model_dir() : dir;
  m->vae = vae::load_vae_model(m->dir / kVaeFile);
  m->flows = flow::load_flow_model(m->dir / kFlowsFile);
  m->vocab = text::Vocab::load(vocab_path(vocab));
  m->generator.emplace(m->vae, m->flows, m->vocab);
  return m;
}

Scene generate_with(const LoadedModel& m, const gen::GenerateOptions& o, gen::GenerateStats* stats) {
  gen::GenerateStats local;
  gen::GenerateStats& s = stats ? *stats : local;
  Scene scene = m.generator->generate(o, &s);
  scene.model = m.dir.string();
  scene.source = {{"kind", "generated"}, {"generator", "umf"}};
  scene.extra_meta["generate"] = {
      {"people", o.people},
      {"seconds", static_cast<double>(scene.num_frames() - 1) / scene.fps()},
      {"prior_steps", o.budget.prior_steps},
      {"stage_ratio", o.budget.stage_ratio},
      {"response_steps", o.budget.response_steps},
      {"solver", flow::solver_name(o.budget.solver)},
      {"cfg", o.budget.cfg},
      {"response_cfg", o.budget.response_cfg},
      {"response_candidates", o.response_candidates},
      {"ground", o.ground},
      {"foot_lock", o.foot_lock},
      {"vae", vae::vae_config_summary(m.vae.config)},
      {"flows", flow::flow_config_summary(m.flows.config)},
      {"prior_evaluations", s.counts.prior_evaluations},
      {"response_evaluations", s.counts.response_evaluations},
      {"gflop", s.flops / 1e9}};
  return scene;
}

}  // namespace umf::cli
