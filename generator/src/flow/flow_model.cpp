// Flow model files (flow_model.h).
#include "umf/generator/flow/flow_model.h"

#include <cstdio>

#include "umf/generator/json_reader.h"
#include "umf/generator/nn/safetensors.h"
#include "umf/motion/error.h"

namespace umf::flow {
namespace {

using nlohmann::json;
constexpr const char* kKind = "umf flows";

nn::TransformerDims dims_of(const TransformerConfig& t) {
  return {t.width, t.heads, t.ff, t.dropout};
}

FlowNetDims flow_net_dims(const TransformerConfig& t, const FlowModel& m, int text_width) {
  FlowNetDims d;
  d.transformer = dims_of(t);
  d.layers = t.layers;
  d.latent_tokens = m.latent_tokens;
  d.latent_dim = m.latent_dim;
  d.text_width = text_width;
  return d;
}

// Registers every tensor of both stages (their stores not yet allocated). With a shared
// backbone S-Flow's tensors go into P-Flow's store (its own stays empty) and its net runs on
// P-Flow's backbone.
void add_networks(FlowModel& m) {
  const FlowConfig& c = m.config;
  const text::TextEncoderConfig prior_text = text_encoder_config(c.prior_text, m.word_dim);
  const text::TextEncoderConfig response_text = text_encoder_config(c.response_text, m.word_dim);
  m.prior.text = text::add_text_encoder(m.prior.store, "pflow.text", prior_text);
  m.prior.net = add_flow_net(m.prior.store, "pflow",
                             flow_net_dims(c.prior, m, prior_text.dims.C), FlowKind::kPrior);
  nn::ParamStore& store = response_store(m);
  m.response.text = text::add_text_encoder(store, "sflow.text", response_text);
  FlowNetDims response = flow_net_dims(c.response, m, response_text.dims.C);
  response.context_input = c.context_input;
  m.response.net = add_flow_net(store, "sflow", response, FlowKind::kResponse,
                                c.shared_backbone ? &m.prior.net.backbone : nullptr);
  ContextAdapterDims a;
  a.transformer = dims_of(c.adapter);
  a.layers = c.context_adapter ? c.adapter.layers : 0;
  a.latent_tokens = m.latent_tokens;
  a.latent_dim = m.latent_dim;
  m.response.adapter = add_context_adapter(store, "sflow.context", a);
}

FlowModel skeleton(const FlowConfig& config, int latent_tokens, int latent_dim, int word_dim,
                   const std::string& where) {
  FlowModel m;
  m.config = config;
  m.latent_tokens = latent_tokens;
  m.latent_dim = latent_dim;
  m.word_dim = word_dim;
  const int side = latent_grid_side(latent_tokens);
  if (side < 0)
    fail(where, "the flows need a square latent token grid; the VAE has " +
                    std::to_string(latent_tokens) + " tokens");
  m.schedule = pyramid_schedule(side, config.stages);
  add_networks(m);
  return m;
}

int positive_member(const json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number_integer() || j[key].get<int>() < 1)
    fail(where, std::string("metadata: '") + key + "' must be a positive integer");
  return j[key].get<int>();
}

}  // namespace

text::TextEncoderConfig text_encoder_config(const TextHeadConfig& head, int word_dim) {
  text::TextEncoderConfig t;
  t.word_dim = word_dim;
  t.max_words = head.max_words;
  t.layers = head.transformer.layers;
  t.dims = dims_of(head.transformer);
  return t;
}

FlowModel make_flow_model(const FlowConfig& config, int latent_tokens, int latent_dim, int word_dim,
                          const std::string& vae_fingerprint, bool with_grads) {
  FlowModel m = skeleton(config, latent_tokens, latent_dim, word_dim, "flow model");
  m.vae_fingerprint = vae_fingerprint;
  m.prior.store.allocate(with_grads);
  m.response.store.allocate(with_grads);
  nn::Rng prior_rng(config.train.seed), response_rng(config.train.seed + 1);
  m.prior.store.initialise(prior_rng);
  m.response.store.initialise(response_rng);
  return m;
}

std::map<std::string, std::string> flow_metadata(const FlowModel& m) {
  return {{"format", kFlowFormat},
          {"version", "1"},
          {"config", flow_config_json(m.config).dump()},
          {"latent", json{{"tokens", m.latent_tokens}, {"dim", m.latent_dim}}.dump()},
          {"word_dim", std::to_string(m.word_dim)},
          {"trained", m.trained},
          {"vae", m.vae_fingerprint}};
}

void save_flow_model(const std::filesystem::path& path, const FlowModel& m) {
  std::vector<nn::ConstTensorView> views = m.prior.store.value_views();
  for (const nn::ConstTensorView& v : m.response.store.value_views()) views.push_back(v);
  nn::safetensors_write(path, views, flow_metadata(m));
}

FlowModel flow_model_of(const std::map<std::string, std::string>& metadata,
                        const std::string& where, bool with_grads) {
  if (metadata_entry(metadata, "format", where, kKind) != kFlowFormat)
    fail(where, "metadata format is '" + metadata.at("format") + "', expected " + kFlowFormat);
  const FlowConfig config =
      flow_config_from_json(metadata_json_entry(metadata, "config", where, kKind),
                            where + ": config");
  const json latent = metadata_json_entry(metadata, "latent", where, kKind);
  const json word_dim = metadata_json_entry(metadata, "word_dim", where, kKind);
  if (!word_dim.is_number_integer() || word_dim.get<int>() < 1)
    fail(where, "metadata: 'word_dim' must be a positive integer");
  FlowModel m = skeleton(config, positive_member(latent, "tokens", where),
                         positive_member(latent, "dim", where), word_dim.get<int>(), where);
  m.vae_fingerprint = metadata_entry(metadata, "vae", where, kKind);
  m.trained = metadata_entry(metadata, "trained", where, kKind);
  if (m.trained != "none" && m.trained != "pflow" && m.trained != "pflow+sflow")
    fail(where, "metadata: 'trained' is '" + m.trained + "', expected none, pflow or pflow+sflow");
  m.prior.store.allocate(with_grads);
  m.response.store.allocate(with_grads);
  return m;
}

FlowModel load_flow_model(const std::filesystem::path& path, const FlowConfig* expected,
                          bool with_grads) {
  const std::string where = path.string();
  const nn::SafetensorsFile file = nn::safetensors_read(path);
  FlowModel m = flow_model_of(file.metadata, where, with_grads);
  if (expected && !(m.config == *expected))
    fail(where, "holds the flows " + flow_config_summary(m.config) + ", expected " +
                    flow_config_summary(*expected) +
                    (m.config.name == expected->name ? " (same name, other settings)" : ""));
  std::vector<nn::TensorView> targets = m.prior.store.value_views();
  for (const nn::TensorView& v : m.response.store.value_views()) targets.push_back(v);
  nn::load_tensors(targets, file);
  return m;
}

std::string weights_fingerprint(const nn::ParamStore& store) {
  uint64_t h = 1469598103934665603ull;
  const auto* bytes = reinterpret_cast<const unsigned char*>(store.values());
  const size_t n = static_cast<size_t>(store.buffer_numel()) * sizeof(float);
  for (size_t i = 0; i < n; ++i) {
    h ^= bytes[i];
    h *= 1099511628211ull;
  }
  char text[17];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(h));
  return text;
}

nn::ParamStore& response_store(FlowModel& m) {
  return m.config.shared_backbone ? m.prior.store : m.response.store;
}
const nn::ParamStore& response_store(const FlowModel& m) {
  return m.config.shared_backbone ? m.prior.store : m.response.store;
}

FlowNets flow_nets(const FlowModel& m) {
  FlowNets nets;
  nets.prior_store = &m.prior.store;
  nets.response_store = &response_store(m);
  nets.prior = &m.prior.net;
  nets.response = &m.response.net;
  nets.adapter = &m.response.adapter;
  nets.schedule = m.schedule;
  nets.response_start_noise = m.config.response_start_noise;
  return nets;
}

TextCondition encode_condition(const FlowModel& m, const text::Vocab& vocab,
                               const std::string& prompt) {
  if (vocab.dim() != m.word_dim)
    fail("text condition", "the vocabulary has " + std::to_string(vocab.dim()) +
                               "-d word vectors; the flows were trained on " +
                               std::to_string(m.word_dim) + "-d ones");
  const auto pooled = [&](const nn::ParamStore& store, const text::TextEncoder& encoder,
                          std::vector<float>& text, std::vector<float>& null_text) {
    const text::WordBatch words =
        text::embed_texts(vocab, {prompt, ""}, encoder.config.max_words);
    text::TextEncoderActs acts;
    text::text_encoder_forward(acts, words.words.data(), words.lengths.data(), store, encoder,
                               words.B, words.W, {});
    const int C = encoder.config.dims.C, S = 1 + words.W;
    text.assign(acts.out.begin(), acts.out.begin() + C);
    null_text.assign(acts.out.begin() + static_cast<size_t>(S) * C,
                     acts.out.begin() + static_cast<size_t>(S) * C + C);
  };
  TextCondition c;
  pooled(m.prior.store, m.prior.text, c.prior, c.prior_null);
  pooled(response_store(m), m.response.text, c.response, c.response_null);
  return c;
}

}  // namespace umf::flow
