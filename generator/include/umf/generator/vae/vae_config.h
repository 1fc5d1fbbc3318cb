// Hyper-parameters of the UMF motion VAE (../shared/docs/UMF-method.md, section 1), read from
// and written to JSON (models/configs/*.json; every checkpoint stores its config).
//
//   {"name": "umf-small", "fps": 30, "max_frames": 300,
//    "width": 128, "layers": 5, "heads": 4, "ff": 256, "dropout": 0.1,
//    "latent_tokens": 16, "latent_dim": 32, "latent_adapter": true,
//    "loss": {"kl": 1e-4, "position": 1, "trajectory": 100, "velocity": 30, "bone_length": 10,
//             "foot_contact": 30},
//    "train": {"batch": 32, "lr": 1e-4, "weight_decay": 0, "epochs": 40, "grad_clip": 1,
//              "warmup_steps": 100, "crop_frames": 120, "noise_warmup_steps": 0, "seed": 1}}
//
// Reading is strict: every key is required except "name", unknown keys are errors, and sizes are
// checked (width divisible by heads, layers odd, latent_dim == width without the adapter).
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace umf::vae {

struct VaeLossWeights {
  float kl = 1e-4f;           // times KL(q || N(0, I)) averaged over latent elements (MLD, UMF)
  float position = 1.f;       // decoded joint positions (InterGen's POSE)
  float trajectory = 100.f;   // the pelvis' position: where the person is (InterGen's TR)
  float velocity = 30.f;      // frame-to-frame joint displacements (InterGen's VEL weight)
  float bone_length = 10.f;   // bone lengths (InterGen's BL)
  float foot_contact = 30.f;  // displacement error of feet the data marks as in contact (FC)
  // the position term's SmoothL1 turns from quadratic to linear at this error (metres; JSON:
  // optional, default 1 cm, vae_loss.h's kGeometricBeta_m): linear errors weigh a limb a metre
  // off as much as one a centimetre off, a wider quadratic part weighs the rare large ones more
  double position_beta_m = 0.01;
  // the same for the velocity term's per-frame displacement errors (metres; JSON: optional,
  // default 1 cm)
  double velocity_beta_m = 0.01;
  bool operator==(const VaeLossWeights&) const = default;
};

struct VaeTrainConfig {
  int batch = 32;             // person sequences per step
  float lr = 1e-4f;           // AdamW, cosine decay to 0 over the run
  float weight_decay = 0.f;
  int epochs = 40;
  float grad_clip = 1.f;      // global gradient norm
  int warmup_steps = 100;
  int crop_frames = 120;      // random crops of at most this many feature rows (speed)
  int noise_warmup_steps = 0; // the latent noise grows linearly from 0 to 1 over these steps:
                              // the decoder learns to read the latent before noise can hide it
  float ema = 0.f;             // the model file keeps an EMA of the weights with this decay per
                              // step (0: the last step's weights; JSON: optional, default 0)
  // Placement augmentation (JSON: optional, default 0: never): with this probability a training
  // window is moved, rigidly, to a random place: turned about its own first pelvis by a uniform
  // yaw, that pelvis put at a uniform point within turn_radius_m of the first person's start.
  // Every one-person clip faces +Z at the origin, so without it the VAE sees its poses (a bow,
  // a wave) there only, while a later person of a group stands anywhere facing anywhere (on the
  // bundled VAE, 0.5 and 3 m gained nothing in 40 epochs: docs/BENCHMARKS.md "The VAE's later
  // persons").
  float turn_probability = 0.f;
  float turn_radius_m = 0.f;  // metres
  uint64_t seed = 1;
  bool operator==(const VaeTrainConfig&) const = default;
};

struct VaeConfig {
  std::string name = "umf-small";
  double fps = 30.0;     // the features' frame rate (InterGen: 30)
  int max_frames = 300;  // feature rows per sequence, at most (positional embeddings)
  int width = 128;       // d: transformer width
  int layers = 5;        // per SkipTransformer (encoder and decoder each), odd
  int heads = 4;
  int ff = 256;          // feed-forward width
  float dropout = 0.1f;
  int latent_tokens = 16;       // p
  int latent_dim = 32;          // r (== width without the adapter)
  bool latent_adapter = true;   // Linear(d -> r) / Linear(r -> d) around the latent
  VaeLossWeights loss;
  VaeTrainConfig train;

  bool operator==(const VaeConfig&) const = default;
};

// Throws umf::Error("<where>: ...") naming the key at fault.
VaeConfig vae_config_from_json(const nlohmann::json& json, const std::string& where);
nlohmann::json vae_config_json(const VaeConfig& config);
VaeConfig read_vae_config(const std::filesystem::path& path);

// Whether two configs build the same network (the same weights fit both): the sizes and the
// frame rate, not the loss weights, the training settings or the dropout rate.
bool same_vae_network(const VaeConfig& a, const VaeConfig& b);

// Checks sizes and ranges (also run by vae_config_from_json).
void check_vae_config(const VaeConfig& config, const std::string& where);

}  // namespace umf::vae
