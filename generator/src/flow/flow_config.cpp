// The flows' hyper-parameters from and to JSON (flow_config.h).
#include "umf/generator/flow/flow_config.h"

#include <cstdio>

#include "umf/generator/json_reader.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"

namespace umf::flow {
namespace {

using nlohmann::json;

std::string number_text(double x) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", x);
  return text;
}

TransformerConfig transformer_from_json(const json& j, const std::string& where, bool skip) {
  const JsonReader r(j, where, {"width", "layers", "heads", "ff", "dropout"});
  TransformerConfig t;
  t.width = r.integer("width", 1, 8192);
  t.layers = r.integer("layers", 1, 63);
  t.heads = r.integer("heads", 1, 256);
  t.ff = r.integer("ff", 1, 65536);
  t.dropout = r.number("dropout", 0, 0.9);
  if (t.width % t.heads != 0)
    fail(where, "width " + std::to_string(t.width) + " is not divisible by heads " +
                    std::to_string(t.heads));
  if (skip && t.layers % 2 != 1)
    fail(where, "layers must be odd (a SkipTransformer has a middle block), got " +
                    std::to_string(t.layers));
  return t;
}

json transformer_json(const TransformerConfig& t) {
  return {{"width", t.width}, {"layers", t.layers}, {"heads", t.heads}, {"ff", t.ff},
          {"dropout", t.dropout}};
}

TextHeadConfig text_from_json(const json& j, const std::string& where) {
  const JsonReader r(j, where, {"width", "layers", "heads", "ff", "dropout", "max_words"});
  TextHeadConfig t;
  json rest = j;
  rest.erase("max_words");
  t.transformer = transformer_from_json(rest, where, false);
  t.max_words = r.integer("max_words", 1, 1024);
  return t;
}

json text_json(const TextHeadConfig& t) {
  json j = transformer_json(t.transformer);
  j["max_words"] = t.max_words;
  return j;
}

FlowTrainConfig train_from_json(const json& j, const std::string& where) {
  const JsonReader r(j, where,
                     {"batch", "lr", "weight_decay", "epochs", "response_epochs", "grad_clip",
                      "warmup_steps", "text_drop", "ema", "seed", "hold_short_clips"});
  FlowTrainConfig t;
  t.batch = r.integer("batch", 1, 65536);
  t.lr = r.number("lr", 1e-8, 1);
  t.weight_decay = r.number("weight_decay", 0, 1);
  t.epochs = r.integer("epochs", 1, 1000000);
  t.response_epochs = r.has("response_epochs") ? r.integer("response_epochs", 1, 1000000) : t.epochs;
  t.grad_clip = r.number("grad_clip", 1e-6, 1e6);
  t.warmup_steps = r.integer("warmup_steps", 0, 100000000);
  t.text_drop = r.number("text_drop", 0, 1);
  if (r.has("ema")) t.ema = r.number("ema", 0, 0.999999);
  t.seed = r.unsigned64("seed");
  if (r.has("hold_short_clips")) t.hold_short_clips = r.boolean("hold_short_clips");
  return t;
}

SamplingDefaults sampling_from_json(const json& j, const std::string& where) {
  const JsonReader r(j, where, {"prior_steps", "response_steps", "solver", "cfg"});
  SamplingDefaults s;
  s.prior_steps = r.integer("prior_steps", 1, 100000);
  s.response_steps = r.integer("response_steps", 1, 100000);
  s.solver = parse_solver(r.text("solver"), where + ": key 'solver'");
  s.cfg = r.number("cfg", 0, 100);
  return s;
}

}  // namespace

void copy_response_paths(FlowConfig& into, const FlowConfig& from) {
  into.response_start_noise = from.response_start_noise;
  into.response_order = from.response_order;
  into.response_time_exponent = from.response_time_exponent;
}

const char* response_order_name(ResponseOrder order) {
  return order == ResponseOrder::kSpatial ? "spatial" : "random";
}

FlowConfig flow_config_from_json(const json& j, const std::string& where) {
  const JsonReader r(
      j, where,
      {"name", "stages", "prior_text", "response_text", "prior", "response", "shared_backbone",
       "adapter", "lambda_recon", "response_start_noise", "response_order",
       "response_time_exponent", "context_input", "max_people", "train", "sampling"});
  FlowConfig c;
  if (r.has("name")) c.name = r.text("name");
  c.stages = r.integer("stages", 1, 8);
  c.prior_text = text_from_json(r.at("prior_text"), where + ": prior_text");
  c.response_text = text_from_json(r.at("response_text"), where + ": response_text");
  c.prior = transformer_from_json(r.at("prior"), where + ": prior", true);
  c.response = transformer_from_json(r.at("response"), where + ": response", true);
  if (r.has("shared_backbone")) c.shared_backbone = r.boolean("shared_backbone");
  if (c.shared_backbone && !(c.prior == c.response))
    fail(where, "shared_backbone needs 'prior' and 'response' of the same size (one backbone)");
  c.context_adapter = !r.at("adapter").is_null();  // null: the no-adapter ablation
  if (c.context_adapter) c.adapter = transformer_from_json(r.at("adapter"), where + ": adapter", false);
  c.lambda_recon = r.number("lambda_recon", 0, 1e6);
  if (r.has("response_start_noise"))
    c.response_start_noise = r.number("response_start_noise", 0, 100);
  if (r.has("context_input")) c.context_input = r.boolean("context_input");
  if (c.context_input && c.shared_backbone)
    fail(where, "context_input needs S-Flow's own backbone (shared_backbone false)");
  if (r.has("response_time_exponent"))
    c.response_time_exponent = r.number("response_time_exponent", 1, 10);
  if (r.has("response_order")) {
    const std::string order = r.text("response_order");
    if (order == "spatial")
      c.response_order = ResponseOrder::kSpatial;
    else if (order != "random")
      fail(where, "response_order '" + order + "' is neither 'random' nor 'spatial'");
  }
  c.max_people = r.integer("max_people", 2, 1024);
  c.train = train_from_json(r.at("train"), where + ": train");
  c.sampling = sampling_from_json(r.at("sampling"), where + ": sampling");
  if (c.sampling.prior_steps < c.stages)
    fail(where, "sampling.prior_steps " + std::to_string(c.sampling.prior_steps) +
                    " is fewer than the " + std::to_string(c.stages) + " pyramid stages");
  return c;
}

json flow_config_json(const FlowConfig& c) {
  return {{"name", c.name},
          {"stages", c.stages},
          {"prior_text", text_json(c.prior_text)},
          {"response_text", text_json(c.response_text)},
          {"prior", transformer_json(c.prior)},
          {"response", transformer_json(c.response)},
          {"shared_backbone", c.shared_backbone},
          {"adapter", c.context_adapter ? transformer_json(c.adapter) : json(nullptr)},
          {"lambda_recon", c.lambda_recon},
          {"response_start_noise", c.response_start_noise},
          {"response_order", response_order_name(c.response_order)},
          {"response_time_exponent", c.response_time_exponent},
          {"context_input", c.context_input},
          {"max_people", c.max_people},
          {"train",
           {{"batch", c.train.batch},
            {"lr", c.train.lr},
            {"weight_decay", c.train.weight_decay},
            {"epochs", c.train.epochs},
            {"response_epochs", c.train.response_epochs},
            {"grad_clip", c.train.grad_clip},
            {"warmup_steps", c.train.warmup_steps},
            {"text_drop", c.train.text_drop},
            {"ema", c.train.ema},
            {"seed", c.train.seed},
            {"hold_short_clips", c.train.hold_short_clips}}},
          {"sampling",
           {{"prior_steps", c.sampling.prior_steps},
            {"response_steps", c.sampling.response_steps},
            {"solver", solver_name(c.sampling.solver)},
            {"cfg", c.sampling.cfg}}}};
}

FlowConfig read_flow_config(const std::filesystem::path& path) {
  const json j = json::parse(read_file_text(path), nullptr, false);
  if (j.is_discarded()) fail(path.string(), "not valid JSON");
  return flow_config_from_json(j, path.string());
}

bool same_flow_network(const FlowConfig& a, const FlowConfig& b) {
  FlowConfig network = a;
  network.name = b.name;
  network.train = b.train;
  network.sampling = b.sampling;
  copy_response_paths(network, b);  // how S-Flow is trained, not its size
  return network == b;
}

std::string flow_config_summary(const FlowConfig& c) {
  const auto net = [](const TransformerConfig& t) {
    return "width " + std::to_string(t.width) + ", " + std::to_string(t.layers) + " layers";
  };
  return c.name + " (P-Flow " + net(c.prior) + ", " + std::to_string(c.stages) +
         " stages; S-Flow " + (c.shared_backbone ? "on P-Flow's backbone" : net(c.response)) +
         "; adapter " +
         (c.context_adapter ? net(c.adapter) : std::string("none: the latents' mean")) +
         (c.response_start_noise > 0
              ? "; reaction start noise " + number_text(c.response_start_noise)
              : std::string()) +
         (c.context_input ? "; the context as an input" : std::string()) +
         (c.response_order == ResponseOrder::kSpatial ? "; responders in spatial order"
                                                      : std::string()) +
         (c.response_time_exponent != 1.f
              ? "; S-Flow times u^" + number_text(c.response_time_exponent)
              : std::string()) +
         ")";
}

}  // namespace umf::flow
