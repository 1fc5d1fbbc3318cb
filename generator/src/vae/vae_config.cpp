// VAE hyper-parameters from and to JSON (vae_config.h).
#include "umf/generator/vae/vae_config.h"

#include <cmath>
#include <set>

#include "umf/generator/json_reader.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"

namespace umf::vae {
namespace {

using nlohmann::json;

VaeLossWeights loss_from_json(const json& j, const std::string& where) {
  const JsonReader r(j, where + ": loss",
                     {"kl", "position", "trajectory", "velocity", "bone_length", "foot_contact",
                      "position_beta_m", "velocity_beta_m"});
  VaeLossWeights w;
  w.kl = r.number("kl", 0, 1e6);
  w.position = r.number("position", 0, 1e6);
  w.trajectory = r.number("trajectory", 0, 1e6);
  w.velocity = r.number("velocity", 0, 1e6);
  w.bone_length = r.number("bone_length", 0, 1e6);
  w.foot_contact = r.number("foot_contact", 0, 1e6);
  if (r.has("position_beta_m")) w.position_beta_m = r.real("position_beta_m", 1e-4, 10);
  if (r.has("velocity_beta_m")) w.velocity_beta_m = r.real("velocity_beta_m", 1e-4, 10);
  return w;
}

VaeTrainConfig train_from_json(const json& j, const std::string& where) {
  const JsonReader r(
      j, where + ": train",
      {"batch", "lr", "weight_decay", "epochs", "grad_clip", "warmup_steps", "crop_frames",
       "noise_warmup_steps", "ema", "turn_probability", "turn_radius_m", "seed"});
  VaeTrainConfig t;
  t.batch = r.integer("batch", 1, 4096);
  t.lr = r.number("lr", 1e-8, 1);
  t.weight_decay = r.number("weight_decay", 0, 1);
  t.epochs = r.integer("epochs", 1, 100000);
  t.grad_clip = r.number("grad_clip", 1e-6, 1e6);
  t.warmup_steps = r.integer("warmup_steps", 0, 10000000);
  t.crop_frames = r.integer("crop_frames", 2, 100000);
  t.noise_warmup_steps = r.integer("noise_warmup_steps", 0, 100000000);
  if (r.has("ema")) t.ema = r.number("ema", 0, 0.999999);
  if (r.has("turn_probability")) t.turn_probability = r.number("turn_probability", 0, 1);
  if (r.has("turn_radius_m")) t.turn_radius_m = r.number("turn_radius_m", 0, 100);
  t.seed = r.unsigned64("seed");
  return t;
}

}  // namespace

bool same_vae_network(const VaeConfig& a, const VaeConfig& b) {
  return a.fps == b.fps && a.max_frames == b.max_frames && a.width == b.width &&
         a.layers == b.layers && a.heads == b.heads && a.ff == b.ff &&
         a.latent_tokens == b.latent_tokens && a.latent_dim == b.latent_dim &&
         a.latent_adapter == b.latent_adapter;
}

void check_vae_config(const VaeConfig& c, const std::string& where) {
  if (c.width % c.heads != 0)
    fail(where, "width " + std::to_string(c.width) + " is not divisible by heads " +
                    std::to_string(c.heads));
  if (c.layers % 2 != 1)
    fail(where, "layers must be odd (a SkipTransformer has a middle block), got " +
                    std::to_string(c.layers));
  if (!c.latent_adapter && c.latent_dim != c.width)
    fail(where, "without the latent adapter latent_dim must equal width (" +
                    std::to_string(c.width) + "), got " + std::to_string(c.latent_dim));
  if (!(c.fps > 0 && c.fps <= 1000)) fail(where, "fps must lie in (0, 1000]");
  if (c.train.crop_frames > c.max_frames)
    fail(where, "train.crop_frames " + std::to_string(c.train.crop_frames) +
                    " exceeds max_frames " + std::to_string(c.max_frames));
}

VaeConfig vae_config_from_json(const json& j, const std::string& where) {
  const JsonReader r(j, where,
                 {"name", "fps", "max_frames", "width", "layers", "heads", "ff", "dropout",
                  "latent_tokens", "latent_dim", "latent_adapter", "loss", "train"});
  VaeConfig c;
  if (r.has("name")) c.name = r.text("name");
  c.fps = r.number("fps", 1e-3, 1000);
  c.max_frames = r.integer("max_frames", 2, 10000);
  c.width = r.integer("width", 1, 8192);
  c.layers = r.integer("layers", 1, 63);
  c.heads = r.integer("heads", 1, 256);
  c.ff = r.integer("ff", 1, 65536);
  c.dropout = r.number("dropout", 0, 0.9);
  c.latent_tokens = r.integer("latent_tokens", 1, 1024);
  c.latent_dim = r.integer("latent_dim", 1, 8192);
  c.latent_adapter = r.boolean("latent_adapter");
  c.loss = loss_from_json(r.at("loss"), where);
  c.train = train_from_json(r.at("train"), where);
  check_vae_config(c, where);
  return c;
}

json vae_config_json(const VaeConfig& c) {
  return {{"name", c.name},
          {"fps", c.fps},
          {"max_frames", c.max_frames},
          {"width", c.width},
          {"layers", c.layers},
          {"heads", c.heads},
          {"ff", c.ff},
          {"dropout", c.dropout},
          {"latent_tokens", c.latent_tokens},
          {"latent_dim", c.latent_dim},
          {"latent_adapter", c.latent_adapter},
          {"loss",
           {{"kl", c.loss.kl},
            {"position", c.loss.position},
            {"trajectory", c.loss.trajectory},
            {"velocity", c.loss.velocity},
            {"bone_length", c.loss.bone_length},
            {"foot_contact", c.loss.foot_contact},
            {"position_beta_m", c.loss.position_beta_m},
            {"velocity_beta_m", c.loss.velocity_beta_m}}},
          {"train",
           {{"batch", c.train.batch},
            {"lr", c.train.lr},
            {"weight_decay", c.train.weight_decay},
            {"epochs", c.train.epochs},
            {"grad_clip", c.train.grad_clip},
            {"warmup_steps", c.train.warmup_steps},
            {"crop_frames", c.train.crop_frames},
            {"noise_warmup_steps", c.train.noise_warmup_steps},
            {"ema", c.train.ema},
            {"turn_probability", c.train.turn_probability},
            {"turn_radius_m", c.train.turn_radius_m},
            {"seed", c.train.seed}}}};
}

VaeConfig read_vae_config(const std::filesystem::path& path) {
  const std::string text = read_file_text(path);
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded()) fail(path.string(), "not valid JSON");
  return vae_config_from_json(j, path.string());
}

}  // namespace umf::vae
