// `umf bench generate`: text to N people (N = 1, 2, 4, 8, 16) at the umf-small and umf-release
// sizes with random weights (speed does not depend on them): both text heads, one guided P-Flow
// pass through the pyramid (50 steps), one guided S-Flow pass per further person (10 Euler steps)
// and the VAE decoding every person over the model's window (120 frames, 4 s). Against it, in the
// same run, the uniform baseline the paper compares with (FreeMotion-like): every person its own
// 60-step full-resolution P-Flow pass (no pyramid, symmetric budget), then the same decoding.
// Reported: seconds (median), matrix-product GFLOP per sample, and the slope of the cost in N;
// at umf-release N = 2 the two schedules run in turns and the ratio is the turns' median.
#include <omp.h>

#include <map>
#include <string>
#include <vector>

#include "umf/bench/bench.h"
#include "umf/generator/flow/flow_model.h"
#include "umf/generator/generate.h"
#include "umf/generator/text/vocab.h"

namespace umf::bench {
namespace {

constexpr const char* kPrompt = "two people walk towards each other and shake hands";

struct SizedModel {
  vae::VaeModel vae;
  flow::FlowModel flows;
};

SizedModel random_model(const std::string& name, int word_dim) {
  const std::string dir = std::string(UMF_BENCH_MODELS_DIR) + "/configs/";
  const vae::VaeConfig vc = vae::read_vae_config(dir + name + ".json");
  const vae::FeatureStats stats{std::vector<float>(kFeatureDim, 0.f),
                                std::vector<float>(kFeatureDim, 1.f)};
  SizedModel m{vae::make_vae_model(vc, stats, false), {}};
  m.flows = flow::make_flow_model(flow::read_flow_config(dir + "flows/" + name + ".json"),
                                  vc.latent_tokens, vc.latent_dim, word_dim,
                                  flow::weights_fingerprint(m.vae.store), false);
  m.flows.trained = "pflow+sflow";
  return m;
}

gen::GenerateOptions paper_budget(int people) {
  gen::GenerateOptions o;
  o.text = kPrompt;
  o.people = people;
  o.budget.prior_steps = 50;
  o.budget.response_steps = 10;
  o.budget.solver = flow::Solver::kEuler;
  o.budget.cfg = 3.f;
  o.budget.response_cfg = 3.f;  // guided like P-Flow, as the uniform baseline's every person
  o.response_candidates = 1;    // one S-Flow draw per further person, as the paper samples
  return o;
}

// The uniform baseline for N people: N full-resolution 60-step P-Flow passes, then decoding
// (through a workspace kept between samples, as gen::Generator keeps its own).
void uniform_sample(const SizedModel& m, const text::Vocab& vocab, int people,
                    vae::VaeActs& workspace, nn::FlopCounter* flops) {
  const flow::TextCondition c = flow::encode_condition(m.flows, vocab, kPrompt);
  flow::FlowNets nets = flow::flow_nets(m.flows);
  nets.schedule = flow::pyramid_schedule(m.flows.schedule.full_side, 1);
  flow::SamplerBudget budget;
  budget.prior_steps = 60;
  nn::Rng rng(1);
  std::vector<std::vector<float>> latents;
  for (int n = 0; n < people; ++n)
    latents.push_back(flow::sample_prior(nets, c, people > 1 ? 1 : 0, budget, rng, nullptr, flops));
  gen::decode_people(m.vae, latents, m.vae.config.train.crop_frames, {}, flops, &workspace);
}

// Seconds of `ours` and `theirs`, run in turns `repeats` times (so a slower or faster spell of
// the machine falls on both): the medians of each and the median of the per-turn ratios
// theirs / ours.
struct PairedTimes {
  double ours = 0, theirs = 0, ratio = 0;
};

template <typename A, typename B>
PairedTimes paired_seconds(int repeats, A&& ours, B&& theirs) {
  std::vector<double> a, b, ratio;
  for (int i = 0; i < repeats; ++i) {
    a.push_back(run_seconds(ours));
    b.push_back(run_seconds(theirs));
    ratio.push_back(b.back() / a.back());
  }
  return {median(a), median(b), median(ratio)};
}

nlohmann::json bench_generate(const BenchOptions& options, std::ostream& log) {
  if (options.threads > 0) omp_set_num_threads(options.threads);
  const text::Vocab vocab = text::Vocab::load(std::string(UMF_BENCH_MODELS_DIR) +
                                              "/vocab/wink-sg100d-30k.vocab");
  nlohmann::json out = {{"threads", omp_get_max_threads()},
                        {"prompt", kPrompt},
                        {"prior_steps", 50},
                        {"response_steps", 10},
                        {"stage_ratio", flow::SamplerBudget{}.stage_ratio},
                        {"uniform_steps", 60}};
  const int repeats = std::max(1, options.repeats);
  for (const char* name : {"umf-small", "umf-release"}) {
    const SizedModel m = random_model(name, vocab.dim());
    const gen::Generator generator(m.vae, m.flows, vocab);
    const std::string key = std::string(name) == "umf-small" ? "small" : "release";
    nlohmann::json seconds = nlohmann::json::object(), gflop = nlohmann::json::object();
    for (int people : {1, 2, 4, 8, 16}) {
      const gen::GenerateOptions o = paper_budget(people);
      gen::GenerateStats stats;
      generator.generate(o, &stats);  // warm-up and the FLOPs
      const double s = median_seconds(repeats, [&] { generator.generate(o); });
      seconds[std::to_string(people)] = s;
      gflop[std::to_string(people)] = stats.flops / 1e9;
      log << "generate " << name << " N = " << people << ": " << s << " s, " << stats.flops / 1e9
          << " GFLOP (" << stats.counts.prior_evaluations << " P-Flow + "
          << stats.counts.response_evaluations << " S-Flow evaluations)\n";
    }
    out[key + "_s"] = seconds;
    out[key + "_gflop"] = gflop;
    // the cost of each further person: least squares slope over N
    double sn = 0, ss = 0, snn = 0, sns = 0;
    for (const auto& [n, s] : seconds.items()) {
      const double x = std::stod(n), y = s.get<double>();
      sn += x;
      ss += y;
      snn += x * x;
      sns += x * y;
    }
    const double k = static_cast<double>(seconds.size());
    out[key + "_slope_s_per_person"] = (k * sns - sn * ss) / (k * snn - sn * sn);
    if (key == "release") {
      nn::FlopCounter flops;
      vae::VaeActs workspace;
      uniform_sample(m, vocab, 2, workspace, &flops);
      const gen::GenerateOptions o = paper_budget(2);
      const PairedTimes t = paired_seconds(
          repeats, [&] { generator.generate(o); },
          [&] { uniform_sample(m, vocab, 2, workspace, nullptr); });
      out["release_n2_s"] = t.ours;
      out["release_n2_gflop"] = gflop["2"];
      out["uniform_n2_s"] = t.theirs;
      out["uniform_n2_gflop"] = flops.flops / 1e9;
      out["uniform_ratio_n2"] = t.ratio;
      log << "generate umf-release N = 2, in turns with the uniform baseline: " << t.ours
          << " s vs " << t.theirs << " s (" << flops.flops / 1e9 << " GFLOP): " << t.ratio
          << "x (median of the turns' ratios)\n";
    }
  }
  return out;
}

}  // namespace

const Benchmark& generate_benchmark() {
  static const Benchmark b{"generate",
                           "text to N = 1..16 people at umf-small and umf-release size (random "
                           "weights), against a uniform 60-step baseline",
                           bench_generate};
  return b;
}

}  // namespace umf::bench
