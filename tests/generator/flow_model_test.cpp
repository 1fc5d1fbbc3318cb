// The flows' configs and model files: strict JSON, every bundled config readable, a file round
// trip that reproduces the sampler's output bit for bit, and clear refusals (another config,
// another VAE's flows, a damaged file).
#include <gtest/gtest.h>

#include <filesystem>

#include "../common/errors.h"
#include "../common/test_paths.h"
#include "umf/generator/flow/flow_model.h"
#include "umf/generator/generate.h"
#include "umf/generator/nn/safetensors.h"
#include "umf/generator/vae/vae_config.h"
#include "umf/generator/vae/vae_model.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"

namespace umf::flow {
namespace {

using nlohmann::json;
using test::error_of;

// A tiny config: every transformer width 16, 2 heads, 1 or 3 layers.
FlowConfig tiny_config() {
  FlowConfig c;
  c.name = "tiny";
  const TransformerConfig t{16, 3, 2, 32, 0.f};
  c.prior_text.transformer = {16, 1, 2, 32, 0.f};
  c.prior_text.max_words = 8;
  c.response_text = c.prior_text;
  c.prior = t;
  c.response = t;
  c.adapter = {16, 1, 2, 32, 0.f};
  c.max_people = 4;
  return c;
}

text::Vocab tiny_vocab() {
  text::VocabData d;
  d.dim = 4;
  d.words = {"walks", "jumps", "forward", "a", "person"};
  for (size_t i = 0; i < d.words.size() * d.dim; ++i)
    d.vectors.push_back(static_cast<float>((i * 37) % 11) / 11.f - 0.5f);
  d.unknown.assign(d.dim, 0.1f);
  return text::Vocab::from_data(d);
}

// A model read back samples three finite people, the same as the model it was saved from.
void expect_samples_three_people_alike(const FlowModel& back, const FlowModel& saved,
                                       const text::Vocab& vocab) {
  const auto sample = [&](const FlowModel& model) {
    const TextCondition text = encode_condition(model, vocab, "two people walk");
    SamplerBudget budget;
    budget.prior_steps = 4;
    budget.response_steps = 2;
    nn::Rng rng(5);
    return sample_people(flow_nets(model), text, 3, budget, rng);
  };
  const auto people = sample(back);
  ASSERT_EQ(people.size(), 3u);
  for (const auto& z : people)
    for (float v : z) ASSERT_TRUE(std::isfinite(v));
  EXPECT_EQ(people, sample(saved));
}

TEST(FlowModelTest, ConfigJsonIsStrictAndRoundTrips) {
  const FlowConfig c = tiny_config();
  EXPECT_EQ(flow_config_from_json(flow_config_json(c), "f.json"), c);
  json j = flow_config_json(c);
  j["stagse"] = 2;
  EXPECT_EQ(error_of([&] { flow_config_from_json(j, "f.json"); }), "f.json: unknown key 'stagse'");
  j = flow_config_json(c);
  j["prior"]["layers"] = 4;
  EXPECT_NE(error_of([&] { flow_config_from_json(j, "f.json"); })
                .find("f.json: prior: layers must be odd"),
            std::string::npos);
  j = flow_config_json(c);
  j["sampling"]["solver"] = "heun";
  EXPECT_NE(error_of([&] { flow_config_from_json(j, "f.json"); }).find("heun"), std::string::npos);
  j = flow_config_json(c);
  j["train"].erase("text_drop");
  EXPECT_EQ(error_of([&] { flow_config_from_json(j, "f.json"); }),
            "f.json: train: missing key 'text_drop'");
  j = flow_config_json(c);
  j["train"].erase("response_epochs");  // optional: S-Flow trains as long as P-Flow then
  j["train"]["epochs"] = 7;
  EXPECT_EQ(flow_config_from_json(j, "f.json").train.response_epochs, 7);
  j = flow_config_json(c);
  j["train"].erase("ema");  // optional: no average, the last weights are the model
  EXPECT_EQ(flow_config_from_json(j, "f.json").train.ema, 0.f);
  j["train"]["ema"] = 0.999;
  EXPECT_EQ(flow_config_from_json(j, "f.json").train.ema, 0.999f);
  j["train"]["ema"] = 1.0;  // an average that never moves off the initial weights
  EXPECT_NE(error_of([&] { flow_config_from_json(j, "f.json"); }).find("f.json: train: key 'ema'"),
            std::string::npos);
  j = flow_config_json(c);
  j.erase("response_start_noise");  // optional: the paper's noise-free reaction start
  EXPECT_EQ(flow_config_from_json(j, "f.json").response_start_noise, 0.f);
  j["response_start_noise"] = 0.5;
  const FlowConfig noisy = flow_config_from_json(j, "f.json");
  EXPECT_EQ(noisy.response_start_noise, 0.5f);
  EXPECT_TRUE(same_flow_network(noisy, c));  // the same weights fit: S-Flow's training differs
  EXPECT_NE(flow_config_summary(noisy).find("reaction start noise 0.5"), std::string::npos);
  j["response_start_noise"] = -1;
  EXPECT_NE(error_of([&] { flow_config_from_json(j, "f.json"); }).find("response_start_noise"),
            std::string::npos);
  j = flow_config_json(c);
  j.erase("response_order");  // optional: the paper's random order
  EXPECT_EQ(flow_config_from_json(j, "f.json").response_order, ResponseOrder::kRandom);
  j["response_order"] = "spatial";
  const FlowConfig spatial = flow_config_from_json(j, "f.json");
  EXPECT_EQ(spatial.response_order, ResponseOrder::kSpatial);
  EXPECT_EQ(flow_config_from_json(flow_config_json(spatial), "f.json"), spatial);
  EXPECT_TRUE(same_flow_network(spatial, c));
  EXPECT_NE(flow_config_summary(spatial).find("spatial order"), std::string::npos);
  j["response_time_exponent"] = 2;
  const FlowConfig early = flow_config_from_json(j, "f.json");
  EXPECT_EQ(early.response_time_exponent, 2.f);
  EXPECT_TRUE(same_flow_network(early, c));
  EXPECT_NE(flow_config_summary(early).find("S-Flow times u^2"), std::string::npos);
  j.erase("response_time_exponent");  // optional: the paper's uniform times
  EXPECT_EQ(flow_config_from_json(j, "f.json").response_time_exponent, 1.f);
  j["response_time_exponent"] = 0.5;  // would put the times towards 1, not 0
  EXPECT_NE(error_of([&] { flow_config_from_json(j, "f.json"); }).find("response_time_exponent"),
            std::string::npos);
  j.erase("response_time_exponent");
  j["context_input"] = true;  // a network change: S-Flow's input is 3R wide
  const FlowConfig with_context = flow_config_from_json(j, "f.json");
  EXPECT_TRUE(with_context.context_input);
  EXPECT_FALSE(same_flow_network(with_context, c));
  EXPECT_NE(flow_config_summary(with_context).find("the context as an input"), std::string::npos);
  j["shared_backbone"] = true;
  EXPECT_NE(error_of([&] { flow_config_from_json(j, "f.json"); }).find("own backbone"),
            std::string::npos);
  j.erase("shared_backbone");
  j.erase("context_input");
  EXPECT_FALSE(flow_config_from_json(j, "f.json").context_input);
  j["response_order"] = "sorted";
  EXPECT_NE(error_of([&] { flow_config_from_json(j, "f.json"); }).find("response_order 'sorted'"),
            std::string::npos);
  j = flow_config_json(c);
  j.erase("shared_backbone");  // optional: two backbones
  EXPECT_FALSE(flow_config_from_json(j, "f.json").shared_backbone);
  j["shared_backbone"] = true;
  EXPECT_TRUE(flow_config_from_json(j, "f.json").shared_backbone);
  j["response"]["ff"] = 64;  // one backbone cannot have two sizes
  EXPECT_NE(error_of([&] { flow_config_from_json(j, "f.json"); }).find("same size"),
            std::string::npos);
  j = flow_config_json(c);
  j["sampling"]["prior_steps"] = 1;
  EXPECT_NE(error_of([&] { flow_config_from_json(j, "f.json"); }).find("fewer than the 2 pyramid"),
            std::string::npos);
}

TEST(FlowModelTest, EveryBundledConfigReads) {
  const auto dir = std::filesystem::path(UMF_SOURCE_DIR) / "models/configs/flows";
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const FlowConfig c = read_flow_config(entry.path());
    EXPECT_EQ(c.name, entry.path().stem().string());
    ++n;
  }
  EXPECT_GE(n, 7);
  EXPECT_EQ(read_flow_config(dir / "ablation-no-pyramid.json").stages, 1);
  EXPECT_EQ(read_flow_config(dir / "ablation-no-context-path.json").lambda_recon, 0.f);
  EXPECT_TRUE(read_flow_config(dir / "ablation-shared-backbone.json").shared_backbone);
  EXPECT_FALSE(read_flow_config(dir / "umf-small.json").shared_backbone);
  const FlowConfig no_adapter = read_flow_config(dir / "ablation-no-context-adapter.json");
  EXPECT_FALSE(no_adapter.context_adapter);
  // the paper's S-Flow at its sizes; the bundled size's S-Flow takes the persons' mean as its
  // context, as an input, in the spatial order (generator/README.md)
  for (const char* paper : {"umf-paper.json", "umf-release.json"}) {
    const FlowConfig c = read_flow_config(dir / paper);
    EXPECT_TRUE(c.context_adapter) << paper;
    EXPECT_FALSE(c.context_input) << paper;
    EXPECT_EQ(c.response_order, ResponseOrder::kRandom) << paper;
  }
  const FlowConfig small = read_flow_config(dir / "umf-small.json");
  EXPECT_FALSE(small.context_adapter);
  EXPECT_TRUE(small.context_input);
  EXPECT_EQ(small.response_order, ResponseOrder::kSpatial);
  // "adapter": null is written back as null
  EXPECT_TRUE(flow_config_json(no_adapter)["adapter"].is_null());
  EXPECT_EQ(flow_config_from_json(flow_config_json(no_adapter), "f.json"), no_adapter);
}

// The bundled model folder holds the networks models/configs describes, trained with the last
// step of its recipe (runs/umf-small-pose: the fine-tuning configs), and its flows belong to its
// VAE.
TEST(FlowModelTest, BundledModelMatchesItsConfigs) {
  const auto source = std::filesystem::path(UMF_SOURCE_DIR);
  const auto models = source / "models", recipe = source / "runs" / "umf-small-pose";
  const vae::VaeModel v = vae::load_vae_model(models / "umf-small/vae.safetensors");
  EXPECT_TRUE(
      vae::same_vae_network(v.config, vae::read_vae_config(models / "configs/umf-small.json")));
  EXPECT_EQ(v.config, vae::read_vae_config(recipe / "vae-finetune-9.json"));
  const FlowModel f = load_flow_model(models / "umf-small/flows.safetensors");
  EXPECT_TRUE(
      same_flow_network(f.config, read_flow_config(models / "configs/flows/umf-small.json")));
  EXPECT_EQ(f.config, read_flow_config(recipe / "flows-finetune-7.json"));
  EXPECT_EQ(f.trained, "pflow+sflow");
  EXPECT_EQ(f.vae_fingerprint, weights_fingerprint(v.store));
}

// The no-adapter ablation end to end: its file has no Context Adapter tensors, reads back, and
// samples three people deterministically.
TEST(FlowModelTest, ModelWithoutAContextAdapterSavesLoadsAndSamples) {
  const auto dir = test::scratch_dir();
  const text::Vocab vocab = tiny_vocab();
  FlowConfig c = tiny_config();
  c.context_adapter = false;
  FlowModel m = make_flow_model(c, 16, 4, vocab.dim(), "0123abcd", false);
  m.trained = "pflow+sflow";
  for (const nn::TensorView& t : m.response.store.value_views(""))
    EXPECT_EQ(t.name.find("sflow.context."), std::string::npos) << t.name;
  save_flow_model(dir / "flows.safetensors", m);
  const FlowModel back = load_flow_model(dir / "flows.safetensors");
  EXPECT_FALSE(back.config.context_adapter);
  expect_samples_three_people_alike(back, m, vocab);
}

// The shared-backbone ablation's file: S-Flow's tensors beside P-Flow's, no backbone of its own;
// it reads back and samples three people deterministically.
TEST(FlowModelTest, SharedBackboneModelSavesLoadsAndSamples) {
  const auto dir = test::scratch_dir();
  const text::Vocab vocab = tiny_vocab();
  FlowConfig c = tiny_config();
  c.shared_backbone = true;
  FlowModel m = make_flow_model(c, 16, 4, vocab.dim(), "0123abcd", false);
  m.trained = "pflow+sflow";
  EXPECT_EQ(m.response.store.size(), 0);
  EXPECT_EQ(&response_store(m), &m.prior.store);
  // as many weights as the two-backbone model less S-Flow's backbone
  const FlowModel separate = make_flow_model(tiny_config(), 16, 4, vocab.dim(), "0123abcd", false);
  int64_t response_backbone = 0;
  for (int i = 0; i < separate.response.store.size(); ++i)
    if (separate.response.store.name(i).rfind("sflow.backbone.", 0) == 0)
      response_backbone += separate.response.store.numel(i);
  EXPECT_GT(response_backbone, 0);
  EXPECT_EQ(m.prior.store.total_numel(), separate.prior.store.total_numel() +
                                             separate.response.store.total_numel() -
                                             response_backbone);
  save_flow_model(dir / "flows.safetensors", m);
  const nn::SafetensorsFile file = nn::safetensors_read(dir / "flows.safetensors");
  int sflow = 0;
  for (const nn::SafetensorsEntry& e : file.tensors) {
    EXPECT_NE(e.name.rfind("sflow.backbone.", 0), 0u) << e.name;
    sflow += e.name.rfind("sflow.", 0) == 0;
  }
  EXPECT_GT(sflow, 10);
  const FlowModel back = load_flow_model(dir / "flows.safetensors");
  EXPECT_TRUE(back.config.shared_backbone);
  expect_samples_three_people_alike(back, m, vocab);
}

TEST(FlowModelTest, FileRoundTripsBitForBitAndRefusesMismatches) {
  const auto dir = test::scratch_dir();
  const text::Vocab vocab = tiny_vocab();
  FlowModel m = make_flow_model(tiny_config(), 16, 4, vocab.dim(), "0123abcd", false);
  m.trained = "pflow+sflow";
  save_flow_model(dir / "flows.safetensors", m);
  const FlowModel back = load_flow_model(dir / "flows.safetensors");
  EXPECT_EQ(back.config, m.config);
  EXPECT_EQ(back.vae_fingerprint, "0123abcd");
  EXPECT_EQ(back.trained, "pflow+sflow");
  EXPECT_EQ(back.latent_tokens, 16);
  EXPECT_EQ(back.latent_dim, 4);

  const auto sample = [&](const FlowModel& model) {
    const TextCondition c = encode_condition(model, vocab, "a person walks forward");
    nn::Rng rng(5);
    SamplerBudget budget;
    budget.prior_steps = 4;
    budget.response_steps = 2;
    return sample_people(flow_nets(model), c, 3, budget, rng);
  };
  EXPECT_EQ(sample(m), sample(back));

  FlowConfig other = tiny_config();
  other.prior.width = 32;
  EXPECT_NE(error_of([&] { load_flow_model(dir / "flows.safetensors", &other); })
                .find("expected tiny (P-Flow width 32"),
            std::string::npos);
  write_file_atomic(dir / "bad.safetensors", "garbage");
  EXPECT_NE(error_of([&] { load_flow_model(dir / "bad.safetensors"); }).find("bad.safetensors"),
            std::string::npos);
}

TEST(FlowModelTest, GenerateRefusesWhatTheModelCannotDo) {
  vae::VaeConfig vc;
  vc.name = "tiny";
  vc.width = 16;
  vc.layers = 1;
  vc.heads = 2;
  vc.ff = 32;
  vc.latent_tokens = 16;
  vc.latent_dim = 4;
  vc.train.crop_frames = 30;
  const vae::FeatureStats stats{std::vector<float>(kFeatureDim, 0.f),
                                std::vector<float>(kFeatureDim, 1.f)};
  const vae::VaeModel vae = vae::make_vae_model(vc, stats, false);
  const text::Vocab vocab = tiny_vocab();
  FlowModel flows =
      make_flow_model(tiny_config(), 16, 4, vocab.dim(), weights_fingerprint(vae.store), false);
  gen::GenerateOptions o;
  o.text = "a person jumps";
  o.people = 2;
  o.budget.prior_steps = 2;
  o.budget.response_steps = 1;
  EXPECT_NE(error_of([&] { gen::generate_scene(vae, flows, vocab, o); }).find("P-Flow is not trained"),
            std::string::npos);
  flows.trained = "pflow";
  EXPECT_NE(error_of([&] { gen::generate_scene(vae, flows, vocab, o); }).find("S-Flow is not trained"),
            std::string::npos);
  o.people = 1;
  const Scene one = gen::generate_scene(vae, flows, vocab, o);
  EXPECT_EQ(one.num_people(), 1);
  EXPECT_EQ(one.num_frames(), 31);  // the 30-row window: 31 frames
  EXPECT_EQ(one.texts, std::vector<std::string>{"a person jumps"});
  flows.trained = "pflow+sflow";
  o.people = 5;
  EXPECT_EQ(error_of([&] { gen::generate_scene(vae, flows, vocab, o); }),
            "generate: --people 5: this model makes 1 to 4 people");
  o.people = 4;
  o.seconds = 2.0;
  EXPECT_NE(error_of([&] { gen::generate_scene(vae, flows, vocab, o); }).find("--seconds 2.00: this model makes motions of 0.07 to 1.00 s"),
            std::string::npos);
  o.seconds = 0.5;
  const Scene four = gen::generate_scene(vae, flows, vocab, o);
  EXPECT_EQ(four.num_people(), 4);
  EXPECT_EQ(four.num_frames(), 16);
  EXPECT_EQ(four.people[3].p_W, gen::generate_scene(vae, flows, vocab, o).people[3].p_W);
  flows.vae_fingerprint = "ffff";
  EXPECT_NE(error_of([&] { gen::generate_scene(vae, flows, vocab, o); }).find("another VAE"),
            std::string::npos);
}

}  // namespace
}  // namespace umf::flow
