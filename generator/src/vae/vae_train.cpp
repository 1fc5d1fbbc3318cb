// Training the VAE (vae_train.h).
#include "umf/generator/vae/vae_train.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>

#include "umf/generator/data/dataset.h"
#include "umf/generator/nn/optim.h"
#include "umf/generator/nn/safetensors.h"
#include "umf/generator/train_log.h"
#include "umf/generator/vae/vae_roundtrip.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"

namespace umf::vae {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
constexpr int F = kFeatureDim;

using nn::stream;
constexpr uint64_t kEpochStream = 1, kStepStream = 2;

json loss_json(const VaeLossTerms& l) {
  return {{"total", l.total},       {"reconstruction", l.reconstruction},
          {"kl", l.kl},             {"position", l.position}, {"trajectory", l.trajectory},
          {"velocity", l.velocity}, {"bone_length", l.bone_length},
          {"foot_contact", l.foot_contact}};
}

void add_into(VaeLossTerms& sum, const VaeLossTerms& l) {
  sum.total += l.total;
  sum.reconstruction += l.reconstruction;
  sum.kl += l.kl;
  sum.position += l.position;
  sum.trajectory += l.trajectory;
  sum.velocity += l.velocity;
  sum.bone_length += l.bone_length;
  sum.foot_contact += l.foot_contact;
}

VaeLossTerms divided(VaeLossTerms l, double n) {
  for (double* v : {&l.total, &l.reconstruction, &l.kl, &l.position, &l.trajectory, &l.velocity,
                    &l.bone_length, &l.foot_contact})
    *v /= std::max(n, 1.0);
  return l;
}

}  // namespace

std::vector<FeatureMatrix> person_features(Scene scene, double fps) {
  for (Motion& m : scene.people)
    if (std::abs(m.fps - fps) > 1e-9) m = motion_resample(m, fps);
  return scene_features(scene);
}

SequenceSet load_sequences(const fs::path& root, const std::string& split, double fps,
                           bool with_mirrored) {
  const data::DatasetIndex index = data::dataset_open(root, split);
  SequenceSet set;
  for (size_t i = 0; i < index.ids.size(); ++i) {
    const Scene clip = data::dataset_clip(index, i);
    if (clip.num_frames() < 3) continue;
    std::vector<FeatureMatrix> persons = person_features(clip, fps);
    std::vector<FeatureMatrix> mirrored;
    if (with_mirrored) mirrored = person_features(data::scene_mirror(clip), fps);
    const size_t leader = set.sequences.size();
    for (size_t n = 0; n < persons.size(); ++n) {
      if (persons[n].rows() < 2) continue;
      set.leader.push_back(leader);
      set.ids.push_back(index.ids[i] + ":" + std::to_string(n));
      set.sequences.push_back(std::move(persons[n]));
      if (with_mirrored) set.mirrored.push_back(std::move(mirrored[n]));
    }
  }
  if (set.sequences.empty()) fail(root.string(), "split '" + split + "' has no usable clip");
  return set;
}

WindowFrame window_frame(const FeatureMatrix& leader, int64_t row) {
  const auto p = [&](int j, int k) { return leader(row, kFeaturePosOffset + 3 * j + k); };
  // across = (right hip - left hip) + (right shoulder - left shoulder) on the floor plane (x, z);
  // forward = cross(+Y, across) = (across_z, 0, -across_x); the yaw takes forward to +Z
  const float ax = p(kRightHip, 0) - p(kLeftHip, 0) + p(kRightShoulder, 0) - p(kLeftShoulder, 0);
  const float az = p(kRightHip, 2) - p(kLeftHip, 2) + p(kRightShoulder, 2) - p(kLeftShoulder, 2);
  WindowFrame f;
  const float norm = std::sqrt(ax * ax + az * az);
  if (norm > 1e-6f) {
    const float fx = az / norm, fz = -ax / norm;
    f.cos_yaw = fz;
    f.sin_yaw = -fx;
  }
  f.origin_x = p(kPelvis, 0);
  f.origin_z = p(kPelvis, 2);
  return f;
}

namespace {

// (x, z) <- (c x + s z, -s x + c z): the yaw of a window frame (s = -sin for its inverse).
inline void yaw_xz(float* v, float c, float s) {
  const float x = v[0], z = v[2];
  v[0] = c * x + s * z;
  v[2] = -s * x + c * z;
}

}  // namespace

void to_window_frame(float* rows, int64_t n, const WindowFrame& f) {
  for (int64_t r = 0; r < n; ++r) {
    float* row = rows + r * F;
    for (int j = 0; j < kNumJoints; ++j) {
      float* pos = row + kFeaturePosOffset + 3 * j;
      pos[0] -= f.origin_x;
      pos[2] -= f.origin_z;
      yaw_xz(pos, f.cos_yaw, f.sin_yaw);
      yaw_xz(row + kFeatureVelOffset + 3 * j, f.cos_yaw, f.sin_yaw);
    }
  }
}

void from_window_frame(float* rows, int64_t n, const WindowFrame& f) {
  for (int64_t r = 0; r < n; ++r) {
    float* row = rows + r * F;
    for (int j = 0; j < kNumJoints; ++j) {
      float* pos = row + kFeaturePosOffset + 3 * j;
      yaw_xz(pos, f.cos_yaw, -f.sin_yaw);
      pos[0] += f.origin_x;
      pos[2] += f.origin_z;
      yaw_xz(row + kFeatureVelOffset + 3 * j, f.cos_yaw, -f.sin_yaw);
    }
  }
}

WindowFrame placed_window_frame(const WindowFrame& f, const float* first_row, float yaw, float x,
                                float z) {
  // p' = R (p - o) is the window frame, q its first pelvis there; the move is p'' = R2 (p' - q) +
  // (x, z) = R2 R (p - o') with o' = o + R^-1 q - (R2 R)^-1 (x, z): one window frame again
  float q[3] = {first_row[kFeaturePosOffset + 3 * kPelvis] - f.origin_x, 0.f,
                first_row[kFeaturePosOffset + 3 * kPelvis + 2] - f.origin_z};
  yaw_xz(q, f.cos_yaw, f.sin_yaw);
  const float c2 = std::cos(yaw), s2 = std::sin(yaw);
  WindowFrame out;
  out.cos_yaw = f.cos_yaw * c2 - f.sin_yaw * s2;
  out.sin_yaw = f.sin_yaw * c2 + f.cos_yaw * s2;
  yaw_xz(q, f.cos_yaw, -f.sin_yaw);  // R^-1 q
  float place[3] = {x, 0.f, z};
  yaw_xz(place, out.cos_yaw, -out.sin_yaw);  // (R2 R)^-1 (x, z)
  out.origin_x = f.origin_x + q[0] - place[0];
  out.origin_z = f.origin_z + q[2] - place[2];
  return out;
}

FeatureStats window_feature_stats(const SequenceSet& set, const VaeConfig& config) {
  FeatureStatsAccumulator acc;
  std::vector<float> window;
  for (size_t i = 0; i < set.sequences.size(); ++i) {
    const FeatureMatrix& m = set.sequences[i];
    for (const auto& [start, rows] : vae_windows(config, m.rows())) {
      window.assign(m.data() + start * F, m.data() + (start + rows) * F);
      to_window_frame(window.data(), rows, window_frame(set.sequences[set.leader[i]], start));
      acc.add(window.data(), rows);
    }
  }
  return acc.stats();
}

VaeBatch make_batch(const std::vector<const FeatureMatrix*>& sequences,
                    const std::vector<int64_t>& starts, const std::vector<int>& lengths,
                    const FeatureStats& stats, const std::vector<WindowFrame>* frames) {
  VaeBatch batch;
  batch.B = static_cast<int>(sequences.size());
  batch.lengths = lengths;
  batch.T = *std::max_element(lengths.begin(), lengths.end());
  batch.x.assign(static_cast<size_t>(batch.B) * batch.T * F, 0.f);
  for (int b = 0; b < batch.B; ++b) {
    const FeatureMatrix& m = *sequences[b];
    float* row = &batch.x[static_cast<size_t>(b) * batch.T * F];
    std::copy(m.data() + starts[b] * F, m.data() + (starts[b] + lengths[b]) * F, row);
    if (frames) to_window_frame(row, lengths[b], (*frames)[b]);
    normalise_features(row, lengths[b], stats);
  }
  return batch;
}

VaeTrainer::VaeTrainer(VaeModel& model)
    : model_(model),
      adamw_(model.store, nn::AdamWConfig{model.config.train.lr, 0.9f, 0.999f, 1e-8f,
                                          model.config.train.weight_decay}) {}

VaeLossTerms VaeTrainer::step(const VaeBatch& batch, float lr, nn::Rng& rng, float noise_scale) {
  nn::ParamStore& store = model_.store;
  const nn::RunMode mode{true, &rng};
  store.zero_grad();
  vae_encode(acts_, batch.x.data(), batch.lengths.data(), store, model_.vae, batch.B, batch.T,
             /*sample=*/true, mode, &rng, nullptr, noise_scale);
  vae_decode(acts_, acts_.z.data(), batch.lengths.data(), store, model_.vae, batch.B, batch.T,
             mode);
  const VaeLossTerms loss =
      vae_loss(acts_, batch.x.data(), model_.stats, model_.config, dout_, dmu_, dlogvar_);
  vae_backward(store, scratch_, dout_.data(), dmu_.data(), dlogvar_.data(), acts_, batch.x.data(),
               model_.vae);
  grad_norm_ = nn::clip_grad_norm(store, model_.config.train.grad_clip);
  if (!std::isfinite(grad_norm_) || !std::isfinite(loss.total))
    fail("train vae", "the loss or its gradient is not finite at step " +
                          std::to_string(adamw_.step_count() + 1) +
                          " (lower the learning rate?)");
  adamw_.step(store, lr);
  return loss;
}

PositionError evaluate_vae(const VaeModel& model, const SequenceSet& set, size_t max_sequences,
                           int batch) {
  // every window of every sequence, as the model will be used (vae_roundtrip.h)
  const size_t n = max_sequences > 0 ? std::min(max_sequences, set.sequences.size())
                                     : set.sequences.size();
  std::vector<const FeatureMatrix*> seqs;
  std::vector<int64_t> starts;
  std::vector<int> lengths;
  std::vector<WindowFrame> frames;
  for (size_t i = 0; i < n; ++i)
    for (const auto& [start, rows] : vae_windows(model.config, set.sequences[i].rows())) {
      seqs.push_back(&set.sequences[i]);
      starts.push_back(start);
      lengths.push_back(rows);
      frames.push_back(window_frame(set.sequences[set.leader[i]], start));
    }
  PositionError total;
  VaeActs acts;
  const nn::RunMode infer{};
  for (size_t first = 0; first < seqs.size(); first += batch) {
    const size_t last = std::min(seqs.size(), first + batch);
    const std::vector<WindowFrame> batch_frames(frames.begin() + first, frames.begin() + last);
    const VaeBatch b = make_batch({seqs.begin() + first, seqs.begin() + last},
                                  {starts.begin() + first, starts.begin() + last},
                                  {lengths.begin() + first, lengths.begin() + last}, model.stats,
                                  &batch_frames);
    vae_encode(acts, b.x.data(), b.lengths.data(), model.store, model.vae, b.B, b.T, false, infer,
               nullptr);
    vae_decode(acts, acts.z.data(), b.lengths.data(), model.store, model.vae, b.B, b.T, infer);
    const PositionError e = vae_position_error(acts, b.x.data(), model.stats);
    total.sum_m += e.sum_m;
    total.rows += e.rows;
  }
  return total;
}

namespace {

struct RunState {
  int epoch = 0;  // finished epochs
};

// An epoch's batches: sequence index, mirrored, start, length, and where a moved window goes.
struct Item {
  size_t sequence;
  bool mirrored;
  int64_t start;
  int length;
  bool moved = false;
  float yaw = 0, x = 0, z = 0;  // radians; metres in the window frame
};

std::vector<Item> epoch_items(const SequenceSet& data, const VaeConfig& c, int epoch) {
  nn::Rng rng = stream(c.train.seed, kEpochStream, static_cast<uint64_t>(epoch));
  std::vector<size_t> order(data.sequences.size());
  std::iota(order.begin(), order.end(), size_t{0});
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
  std::vector<Item> items;
  for (size_t s : order) {
    Item it;
    it.sequence = s;
    it.mirrored = !data.mirrored.empty() && rng.uniform() < 0.5f;
    const int64_t rows = data.sequences[s].rows();
    it.length = static_cast<int>(std::min<int64_t>(rows, c.train.crop_frames));
    it.start = static_cast<int64_t>(rng.below(static_cast<uint64_t>(rows - it.length + 1)));
    if (c.train.turn_probability > 0) {  // drawn only then: runs without keep their streams
      it.moved = rng.uniform() < c.train.turn_probability;
      constexpr float kTwoPi = 6.28318530718f;
      it.yaw = kTwoPi * rng.uniform();
      const float radius = c.train.turn_radius_m * std::sqrt(rng.uniform()),
                  bearing = kTwoPi * rng.uniform();
      it.x = radius * std::cos(bearing);
      it.z = radius * std::sin(bearing);
    }
    items.push_back(it);
  }
  return items;
}

}  // namespace

VaeTrainResult train_vae(const VaeTrainOptions& o, const VaeTrainCallbacks& callbacks) {
  const auto started = std::chrono::steady_clock::now();
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) fail(o.out.string(), "cannot create the output folder: " + ec.message());
  const fs::path checkpoint = o.out / "checkpoint.safetensors", log = o.out / "log.jsonl";

  // the run's config and statistics: new, or the checkpoint's
  VaeConfig config = o.config;
  int first_epoch = 0;
  std::optional<nn::SafetensorsFile> resumed;
  if (o.resume) {
    if (!fs::exists(checkpoint))
      fail(checkpoint.string(), "no checkpoint to resume from (start without --resume)");
    resumed = nn::safetensors_read(checkpoint);
    const VaeConfig stored = vae_config_of(resumed->metadata, checkpoint.string());
    if (!(stored == config))
      fail(checkpoint.string(), "was trained with " + vae_config_summary(stored) +
                                    " and other settings than the config given (" +
                                    vae_config_summary(config) +
                                    "); resume with the same config and --epochs");
  } else if (fs::exists(checkpoint)) {
    fail(checkpoint.string(), "exists already: use --resume to continue that run, or another --out");
  }

  const SequenceSet train = load_sequences(o.data, "train", config.fps, true);
  std::optional<SequenceSet> val;
  if (o.eval_sequences > 0) val = load_sequences(o.data, "val", config.fps, false);

  // a resumed run keeps the statistics it was trained with (the same data gives the same ones),
  // a fine-tuned one those of the model it starts from (its latents mean what they meant)
  std::optional<nn::SafetensorsFile> init;
  if (!resumed && !o.init.empty()) init = nn::safetensors_read(o.init);
  FeatureStats stats = resumed ? vae_stats_of(resumed->metadata, checkpoint.string())
                       : init  ? vae_stats_of(init->metadata, o.init.string())
                               : window_feature_stats(train, config);
  VaeModel model = make_vae_model(config, std::move(stats), true);
  if (init) {
    const VaeConfig from = vae_config_of(init->metadata, o.init.string());
    if (!same_vae_network(from, config))
      fail(o.init.string(), "holds the VAE " + vae_config_summary(from) +
                                ", which is not the network of the config given (" +
                                vae_config_summary(config) + ")");
    nn::load_into(model.store, *init);
    init.reset();
  }
  VaeTrainer trainer(model);
  std::optional<nn::Ema> ema;
  if (config.train.ema > 0) ema.emplace(model.store, config.train.ema, /*warmup=*/true);
  nn::Ema* ema_or_null = ema ? &*ema : nullptr;
  if (resumed) {
    const auto metadata =
        nn::load_training_state(*resumed, model.store, trainer.optimiser(), ema_or_null);
    first_epoch = std::stoi(metadata.at("epoch"));
    trim_log(log, first_epoch);
    resumed.reset();  // the file's bytes are not needed while training
  } else {
    write_file_atomic(o.out / "config.json", vae_config_json(config).dump(2) + "\n");
    write_file_atomic(log, "");
  }

  const int64_t batches_per_epoch =
      (static_cast<int64_t>(train.sequences.size()) + config.train.batch - 1) / config.train.batch;
  const nn::CosineSchedule schedule{config.train.lr, 0.f, config.train.warmup_steps,
                                    batches_per_epoch * config.train.epochs};
  VaeTrainResult result;
  result.epochs_done = first_epoch;
  for (int epoch = first_epoch; epoch < config.train.epochs; ++epoch) {
    const auto epoch_start = std::chrono::steady_clock::now();
    const std::vector<Item> items = epoch_items(train, config, epoch);
    VaeLossTerms sum;
    double grad_norm_sum = 0;
    int64_t steps = 0;
    for (size_t first = 0; first < items.size(); first += config.train.batch, ++steps) {
      std::vector<const FeatureMatrix*> seqs;
      std::vector<int64_t> starts;
      std::vector<int> lengths;
      std::vector<WindowFrame> frames;
      for (size_t i = first; i < std::min(items.size(), first + config.train.batch); ++i) {
        const Item& it = items[i];
        const auto& set = it.mirrored ? train.mirrored : train.sequences;
        seqs.push_back(&set[it.sequence]);
        starts.push_back(it.start);
        lengths.push_back(it.length);
        const WindowFrame frame = window_frame(set[train.leader[it.sequence]], it.start);
        frames.push_back(it.moved
                             ? placed_window_frame(frame, set[it.sequence].row(it.start).data(),
                                                   it.yaw, it.x, it.z)
                             : frame);
      }
      const VaeBatch batch = make_batch(seqs, starts, lengths, model.stats, &frames);
      const int64_t step = trainer.optimiser().step_count();
      nn::Rng rng = stream(config.train.seed, kStepStream, static_cast<uint64_t>(step));
      const int warmup = config.train.noise_warmup_steps;
      const float noise = warmup > 0 ? std::min(1.f, static_cast<float>(step) / warmup) : 1.f;
      const VaeLossTerms loss = trainer.step(batch, nn::cosine_lr(schedule, step), rng, noise);
      if (ema) ema->update(model.store);
      add_into(sum, loss);
      grad_norm_sum += trainer.last_grad_norm();
      if (callbacks.on_step) callbacks.on_step(epoch, steps + 1, batches_per_epoch, loss.total);
    }
    VaeEpochReport report;
    report.epoch = epoch + 1;
    report.epochs = config.train.epochs;
    report.step = trainer.optimiser().step_count();
    report.lr = nn::cosine_lr(schedule, report.step);
    report.loss = divided(sum, static_cast<double>(steps));
    report.grad_norm = grad_norm_sum / std::max<int64_t>(steps, 1);
    // validation and the model file see the weights the file keeps: the EMA when there is one
    if (ema) ema->swap(model.store);
    if (val) report.val_mpjpe_mm = evaluate_vae(model, *val, o.eval_sequences).mean_mm();
    if (ema) ema->swap(model.store);
    report.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_start).count();

    // checkpoint first, then the log line and the model: a crash in between loses nothing the
    // resumed run would not redo
    std::map<std::string, std::string> metadata = vae_metadata(model);
    metadata["epoch"] = std::to_string(report.epoch);
    nn::save_training_state(checkpoint, model.store, trainer.optimiser(), ema_or_null, metadata);
    append_log_line(log, {{"epoch", report.epoch},
                     {"step", report.step},
                     {"lr", report.lr},
                     {"loss", loss_json(report.loss)},
                     {"grad_norm", report.grad_norm},
                     {"val_mpjpe_mm", report.val_mpjpe_mm},
                     {"seconds", report.seconds}});
    if (ema) ema->swap(model.store);
    save_vae_model(o.out / "vae.safetensors", model,
                   {{"epoch", std::to_string(report.epoch)},
                    {"val_mpjpe_mm", std::to_string(report.val_mpjpe_mm)}});
    if (ema) ema->swap(model.store);
    result.epochs_done = report.epoch;
    result.val_mpjpe_mm = report.val_mpjpe_mm;
    if (callbacks.on_epoch) callbacks.on_epoch(report);
    const double minutes =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() / 60;
    if (o.max_minutes > 0 && minutes >= o.max_minutes) break;
  }
  result.complete = result.epochs_done >= config.train.epochs;
  return result;
}

}  // namespace umf::vae
