// Training P-Flow and S-Flow (flow_trainer.h).
#include "umf/generator/flow/flow_trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>

#include "umf/generator/flow/flow_model.h"
#include "umf/generator/flow/flow_train.h"
#include "umf/generator/nn/optim.h"
#include "umf/generator/nn/safetensors.h"
#include "umf/generator/train_log.h"
#include "umf/generator/vae/vae_model.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"

namespace umf::flow {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
constexpr uint64_t kEpochStream = 11, kStepStream = 12, kValStream = 13;

ResponsePathOptions response_paths(const FlowConfig& c) {
  return {c.lambda_recon, c.response_start_noise, c.response_time_exponent};
}

// One sample's condition: a caption of its clip, or "" (dropped, or the clip has none).
std::string draw_caption(const LatentSet& set, const LatentWindow& w, float drop, nn::Rng& rng) {
  const std::vector<std::string>& captions = set.captions[w.clip];
  const bool dropped = rng.uniform() < drop;
  if (captions.empty()) return "";
  const std::string& caption = captions[rng.below(captions.size())];
  return dropped ? "" : caption;
}

// A stage's text head on a batch of captions, for one training step.
struct TextPass {
  text::WordBatch words;
  text::TextEncoderActs acts;
  std::vector<float> pooled;  // (B, E)

  void forward(const text::Vocab& vocab, const std::vector<std::string>& texts,
               const nn::ParamStore& store, const text::TextEncoder& encoder, nn::RunMode mode) {
    words = text::embed_texts(vocab, texts, encoder.config.max_words);
    text::text_encoder_forward(acts, words.words.data(), words.lengths.data(), store, encoder,
                               words.B, words.W, mode);
    const int C = encoder.config.dims.C, S = 1 + words.W;
    pooled.resize(static_cast<size_t>(words.B) * C);
    for (int b = 0; b < words.B; ++b)
      std::copy_n(&acts.out[static_cast<size_t>(b) * S * C], C, &pooled[static_cast<size_t>(b) * C]);
  }
  // dpooled: (B, E), the loss gradient of the pooled vectors.
  void backward(nn::ParamStore& store, const text::TextEncoder& encoder,
                const std::vector<float>& dpooled) {
    const int C = encoder.config.dims.C, S = 1 + words.W;
    std::vector<float> dout(static_cast<size_t>(words.B) * S * C, 0.f);
    for (int b = 0; b < words.B; ++b)
      std::copy_n(&dpooled[static_cast<size_t>(b) * C], C, &dout[static_cast<size_t>(b) * S * C]);
    text::TextEncoderScratch scratch;
    text::text_encoder_backward(store, scratch, dout.data(), acts, words.words.data(), encoder);
  }
};

struct StepLoss {
  double total = 0, reaction = 0, context = 0;  // on a shared backbone total adds P-Flow's
};

// One stage's data and loss: which windows it learns from and the loss (with gradients added
// into the stage's store) of a batch of them.
class StageLoss {
 public:
  StageLoss(FlowStage stage, FlowModel& model, const text::Vocab& vocab)
      : stage_(stage), model_(model), vocab_(vocab) {}

  nn::ParamStore& store() {
    return stage_ == FlowStage::kPrior ? model_.prior.store : response_store(model_);
  }

  // The windows this stage learns from.
  std::vector<size_t> items(const LatentSet& set) const {
    std::vector<size_t> out;
    for (size_t i = 0; i < set.windows.size(); ++i)
      if (stage_ == FlowStage::kPrior ||
          response_window(set.windows[i], model_.config.response_order))
        out.push_back(i);
    return out;
  }

  StepLoss operator()(const LatentSet& set, const std::vector<size_t>& batch, nn::Rng& rng,
                      bool train) {
    const nn::RunMode mode{train, &rng};
    const float drop = train ? model_.config.train.text_drop : 0.f;
    if (stage_ == FlowStage::kPrior) return prior(set, batch, rng, mode, drop);
    StepLoss l = response(set, batch, rng, mode, drop);
    if (model_.config.shared_backbone) {
      // S-Flow's training moves the backbone P-Flow runs on: P-Flow's loss on the same
      // windows' leaders keeps it a prior (the two tasks share every backbone update)
      l.total += prior(set, batch, rng, mode, drop).total;
    }
    return l;
  }

 private:
  StepLoss prior(const LatentSet& set, const std::vector<size_t>& batch, nn::Rng& rng,
                 nn::RunMode mode, float drop) {
    const size_t PR = static_cast<size_t>(set.P) * set.R;
    std::vector<float> z;
    std::vector<int> dataset;
    std::vector<std::string> texts;
    for (size_t i : batch) {
      const LatentWindow& w = set.windows[i];
      z.insert(z.end(), w.z.begin(), w.z.begin() + PR);  // the leader
      dataset.push_back(w.persons > 1 ? 1 : 0);
      texts.push_back(draw_caption(set, w, drop, rng));
    }
    PriorStage& s = model_.prior;
    text_.forward(vocab_, texts, s.store, s.text, mode);
    std::vector<float> dtext;
    StepLoss l;
    l.total = prior_loss_and_grad(s.store, s.net, model_.schedule, z.data(), text_.pooled.data(),
                                  dataset.data(), static_cast<int>(batch.size()), rng, dtext, mode);
    text_.backward(s.store, s.text, dtext);
    return l;
  }

  StepLoss response(const LatentSet& set, const std::vector<size_t>& batch, nn::Rng& rng,
                    nn::RunMode mode, float drop) {
    const size_t PR = static_cast<size_t>(set.P) * set.R;
    const int B = static_cast<int>(batch.size());
    // each sample: the leader, the others in a random (or the spatial) order, responder m in
    // 1..n-1
    std::vector<std::vector<int>> orders(B);
    std::vector<int> persons(B);
    int M = 1;
    for (int b = 0; b < B; ++b) {
      const LatentWindow& w = set.windows[batch[b]];
      orders[b] = response_persons(w, model_.config.response_order, &rng);
      persons[b] = 1 + static_cast<int>(rng.below(static_cast<uint64_t>(w.persons - 1)));
      M = std::max(M, persons[b]);
    }
    std::vector<float> W(B * PR), previous(static_cast<size_t>(B) * M * PR, 0.f);
    std::vector<std::string> texts;
    for (int b = 0; b < B; ++b) {
      const LatentWindow& w = set.windows[batch[b]];
      const auto person = [&](int p) { return w.z.begin() + static_cast<size_t>(p) * PR; };
      std::copy_n(person(orders[b][persons[b]]), PR, &W[b * PR]);
      for (int m = 0; m < persons[b]; ++m)
        std::copy_n(person(orders[b][m]), PR, &previous[(static_cast<size_t>(b) * M + m) * PR]);
      texts.push_back(draw_caption(set, w, drop, rng));
    }
    ResponseStage& s = model_.response;
    nn::ParamStore& store = response_store(model_);
    text_.forward(vocab_, texts, store, s.text, mode);
    std::vector<float> dtext;
    const ResponseLoss r = response_loss_and_grad(
        store, s.net, s.adapter, W.data(), previous.data(), persons.data(), B, M,
        text_.pooled.data(), response_paths(model_.config), rng, dtext, mode);
    text_.backward(store, s.text, dtext);
    return {r.total, r.reaction, r.context};
  }

  FlowStage stage_;
  FlowModel& model_;
  const text::Vocab& vocab_;
  TextPass text_;
};

// The flows file a fine-tuning run starts from, checked against the model it goes into: the
// same network (sizes, stages, adapter), latent and word sizes; the training settings may differ.
FlowModel init_model(const FlowTrainOptions& o, const FlowModel& into) {
  FlowModel from = load_flow_model(o.init);
  const std::string where = o.init.string();
  FlowConfig network = from.config;  // an S-Flow may gain the context as an input (widened)
  if (o.stage == FlowStage::kResponse && !from.config.context_input)
    network.context_input = into.config.context_input;
  if (!same_flow_network(network, into.config))
    fail(where, "holds the flows " + flow_config_summary(from.config) +
                    ", another network than the config given (" + flow_config_summary(into.config) +
                    ")");
  if (from.latent_tokens != into.latent_tokens || from.latent_dim != into.latent_dim ||
      from.word_dim != into.word_dim)
    fail(where,
         "was trained on other latent or word vector sizes than the VAE and vocabulary given");
  if (o.stage == FlowStage::kResponse && from.trained != "pflow+sflow")
    fail(where, "holds no trained S-Flow to start from");
  return from;
}

// S-Flow's tensors (under `prefix`) from a fine-tuning start; an S-Flow gaining the context as
// an input gets the start's input weights for its state's channels and zeros for the context's,
// so it begins as the start's network.
void copy_response_start(nn::ParamStore& into, const nn::ParamStore& from,
                         const std::string& prefix, const std::string& where) {
  if (into.size() != from.size())
    fail(where, "holds " + std::to_string(from.size()) + " tensors, expected " +
                    std::to_string(into.size()));
  for (int i = 0; i < into.size(); ++i) {
    if (!into.name(i).starts_with(prefix)) continue;
    const int j = from.find(into.name(i));
    if (j < 0) fail(where, "has no tensor '" + into.name(i) + "'");
    const std::vector<int64_t>& a = into.shape(i);
    const std::vector<int64_t>& b = from.shape(j);
    const bool widened = into.name(i) == "sflow.latent_in.weight" && a.size() == 2 &&
                         b.size() == 2 && a[0] == b[0] && a[1] > b[1];
    if (a == b) {
      std::copy(from.value(j), from.value(j) + from.numel(j), into.value(i));
    } else if (!widened) {
      fail(where, "tensor '" + into.name(i) + "' has another shape");
    } else {
      for (int64_t r = 0; r < a[0]; ++r) {
        float* row = into.value(i) + r * a[1];
        std::copy_n(from.value(j) + r * b[1], b[1], row);
        std::fill(row + b[1], row + a[1], 0.f);
      }
    }
  }
}

// The model a run starts from: new flows (P-Flow), or the P-Flow run's output (S-Flow); with
// o.init the stage's weights come from that file.
FlowModel starting_model(const FlowTrainOptions& o, const vae::VaeModel& vae, int word_dim) {
  const std::string vae_id = weights_fingerprint(vae.store);
  const bool from_init = !o.resume && !o.init.empty();  // a resumed run loads its checkpoint
  if (o.stage == FlowStage::kPrior) {
    FlowModel m = make_flow_model(o.config, vae.config.latent_tokens, vae.config.latent_dim,
                                  word_dim, vae_id, true);
    if (from_init) m.prior.store.copy_values_from(init_model(o, m).prior.store, "", o.init);
    return m;
  }
  if (o.prior_flows.empty()) fail("train sflow", "needs the trained P-Flow (the flows file)");
  FlowModel m = load_flow_model(o.prior_flows, nullptr, true);
  const std::string where = o.prior_flows.string();
  if (m.trained == "none") fail(where, "holds no trained P-Flow (train pflow first)");
  if (m.vae_fingerprint != vae_id)
    fail(where, "was trained on the latents of another VAE than " + o.vae.string());
  FlowConfig kept = m.config;  // S-Flow's own epochs, paths, input and adapter are this run's
  kept.train.response_epochs = o.config.train.response_epochs;
  // and how long P-Flow trained (`umf train pflow --epochs`) is no setting S-Flow shares: a
  // P-Flow run shortened on the command line pairs with its config file as it is
  kept.train.epochs = o.config.train.epochs;
  copy_response_paths(kept, o.config);
  kept.context_input = o.config.context_input;
  kept.context_adapter = o.config.context_adapter;
  kept.adapter = o.config.adapter;
  if (!(kept == o.config))
    fail(where, "holds the flows " + flow_config_summary(m.config) +
                    " with other settings than the config given (" + flow_config_summary(o.config) +
                    "): train S-Flow with P-Flow's config (its S-Flow keys and epochs aside)");
  if (m.word_dim != word_dim)
    fail(where, "was trained on " + std::to_string(m.word_dim) + "-d word vectors, the vocabulary has " +
                    std::to_string(word_dim));
  if (!same_flow_network(m.config, o.config)) {
    // another S-Flow network (its input, its adapter): a model of the config given, with the
    // file's P-Flow
    FlowModel other = make_flow_model(o.config, m.latent_tokens, m.latent_dim, m.word_dim,
                                      m.vae_fingerprint, true);
    other.prior.store.copy_values_from(m.prior.store, "", where);
    other.trained = m.trained;
    m = std::move(other);
  }
  m.config = o.config;
  // a new S-Flow from the seed (as make_flow_model draws it), whatever the file holds; on a
  // shared backbone that is S-Flow's own tensors ("sflow.*" in P-Flow's store): P-Flow's
  // training gave them no gradient, but its weight decay may have shrunk them
  nn::Rng rng(o.config.train.seed + 1);
  if (from_init) {
    const FlowModel from = init_model(o, m);
    if (m.config.shared_backbone)
      copy_response_start(m.prior.store, from.prior.store, "sflow.", o.init);
    else
      copy_response_start(m.response.store, from.response.store, "", o.init);
  } else if (m.config.shared_backbone) {
    m.prior.store.initialise(rng, "sflow.");
  } else {
    m.response.store.initialise(rng);
  }
  return m;
}

}  // namespace

const char* flow_stage_name(FlowStage stage) {
  return stage == FlowStage::kPrior ? "pflow" : "sflow";
}

FlowTrainResult train_flow(const FlowTrainOptions& o, const FlowTrainCallbacks& callbacks) {
  const auto started = std::chrono::steady_clock::now();
  const char* name = flow_stage_name(o.stage);
  const fs::path checkpoint = o.out / "checkpoint.safetensors", log = o.out / "log.jsonl";
  std::optional<nn::SafetensorsFile> resumed;
  if (o.resume) {
    if (!fs::exists(checkpoint))
      fail(checkpoint.string(), "no checkpoint to resume from (start without --resume)");
    resumed = nn::safetensors_read(checkpoint);
    const FlowModel stored = flow_model_of(resumed->metadata, checkpoint.string(), false);
    if (!(stored.config == o.config))
      fail(checkpoint.string(), "was trained with " + flow_config_summary(stored.config) +
                                    " and other settings than the config given; resume with the "
                                    "same config and --epochs");
    if (resumed->metadata.count("stage") == 0 || resumed->metadata.at("stage") != name)
      fail(checkpoint.string(), std::string("is not a checkpoint of ") + name);
  } else if (fs::exists(checkpoint)) {
    fail(checkpoint.string(), "exists already: use --resume to continue that run, or another --out");
  }

  const vae::VaeModel vae = vae::load_vae_model(o.vae);
  const text::Vocab vocab = text::Vocab::load(o.vocab);
  FlowModel model = starting_model(o, vae, vocab.dim());
  // every input read and checked before anything is written
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) fail(o.out.string(), "cannot create the output folder: " + ec.message());
  const bool hold = o.config.train.hold_short_clips;
  const LatentSet train = encode_latent_set(vae, o.data, "train", true, hold);
  std::optional<LatentSet> val;
  if (o.val_samples > 0) val = encode_latent_set(vae, o.data, "val", false, hold);
  if (callbacks.on_data) callbacks.on_data(train);

  StageLoss loss(o.stage, model, vocab);
  nn::ParamStore& store = loss.store();
  const FlowTrainConfig& tc = o.config.train;
  nn::AdamW adamw(store, nn::AdamWConfig{tc.lr, 0.9f, 0.999f, 1e-8f, tc.weight_decay});
  std::optional<nn::Ema> ema;
  if (tc.ema > 0) ema.emplace(store, tc.ema, /*warmup=*/true);
  nn::Ema* ema_or_null = ema ? &*ema : nullptr;
  int first_epoch = 0;
  if (resumed) {
    const auto metadata = nn::load_training_state(*resumed, store, adamw, ema_or_null);
    first_epoch = std::stoi(metadata.at("epoch"));
    trim_log(log, first_epoch);
    resumed.reset();
  } else {
    write_file_atomic(o.out / "config.json", flow_config_json(o.config).dump(2) + "\n");
    write_file_atomic(log, "");
  }

  const std::vector<size_t> items = loss.items(train);
  if (items.empty())
    fail(o.data.string(), std::string("the train split has no window for ") + name +
                              (o.stage == FlowStage::kResponse ? " (no multi-person clip)" : ""));
  std::vector<size_t> val_items;
  if (val) {
    val_items = loss.items(*val);
    if (val_items.size() > static_cast<size_t>(o.val_samples)) val_items.resize(o.val_samples);
  }
  const int epochs = o.stage == FlowStage::kPrior ? tc.epochs : tc.response_epochs;
  const int64_t batches = (static_cast<int64_t>(items.size()) + tc.batch - 1) / tc.batch;
  const nn::CosineSchedule schedule{tc.lr, 0.f, tc.warmup_steps, batches * epochs};
  model.trained = o.stage == FlowStage::kPrior ? "pflow" : "pflow+sflow";

  FlowTrainResult result;
  result.epochs_done = first_epoch;
  for (int epoch = first_epoch; epoch < epochs; ++epoch) {
    const auto epoch_start = std::chrono::steady_clock::now();
    std::vector<size_t> order = items;
    nn::Rng shuffle = nn::stream(tc.seed, kEpochStream, static_cast<uint64_t>(epoch));
    for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[shuffle.below(i)]);
    FlowEpochReport report;
    double grad_norms = 0;
    int64_t steps = 0;
    for (size_t first = 0; first < order.size(); first += tc.batch, ++steps) {
      const std::vector<size_t> batch(order.begin() + first,
                                      order.begin() + std::min(order.size(), first + tc.batch));
      const int64_t step = adamw.step_count();
      nn::Rng rng = nn::stream(tc.seed, kStepStream, static_cast<uint64_t>(step));
      store.zero_grad();
      const StepLoss l = loss(train, batch, rng, true);
      const double norm = nn::clip_grad_norm(store, tc.grad_clip);
      if (!std::isfinite(norm) || !std::isfinite(l.total))
        fail(std::string("train ") + name, "the loss or its gradient is not finite at step " +
                                               std::to_string(step + 1) +
                                               " (lower the learning rate?)");
      adamw.step(store, nn::cosine_lr(schedule, step));
      if (ema) ema->update(store);
      report.loss += l.total;
      report.reaction += l.reaction;
      report.context += l.context;
      grad_norms += norm;
      if (callbacks.on_step) callbacks.on_step(epoch, steps + 1, batches, l.total);
    }
    report.stage = o.stage;
    report.epoch = epoch + 1;
    report.epochs = epochs;
    report.step = adamw.step_count();
    report.lr = nn::cosine_lr(schedule, report.step);
    report.loss /= static_cast<double>(std::max<int64_t>(steps, 1));
    report.reaction /= static_cast<double>(std::max<int64_t>(steps, 1));
    report.context /= static_cast<double>(std::max<int64_t>(steps, 1));
    report.grad_norm = grad_norms / static_cast<double>(std::max<int64_t>(steps, 1));
    // validation and the model file see the weights the file keeps: the EMA when there is one
    if (ema) ema->swap(store);
    if (!val_items.empty()) {
      // the same draws every epoch, so the numbers compare; gradients are discarded
      nn::Rng rng = nn::stream(tc.seed, kValStream, 0);
      double sum = 0;
      int64_t n = 0;
      for (size_t first = 0; first < val_items.size(); first += tc.batch, ++n) {
        const std::vector<size_t> batch(
            val_items.begin() + first,
            val_items.begin() + std::min(val_items.size(), first + tc.batch));
        store.zero_grad();
        sum += loss(*val, batch, rng, false).total;
      }
      store.zero_grad();
      report.val_loss = sum / static_cast<double>(n);
    }
    report.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_start).count();

    if (ema) ema->swap(store);

    // checkpoint first, then the log line and the model: a crash in between loses nothing the
    // resumed run would not redo
    std::map<std::string, std::string> metadata = flow_metadata(model);
    metadata["stage"] = name;
    metadata["epoch"] = std::to_string(report.epoch);
    nn::save_training_state(checkpoint, store, adamw, ema_or_null, metadata);
    append_log_line(log, {{"epoch", report.epoch},
                          {"step", report.step},
                          {"lr", report.lr},
                          {"loss", report.loss},
                          {"reaction", report.reaction},
                          {"context", report.context},
                          {"grad_norm", report.grad_norm},
                          {"val_loss", report.val_loss},
                          {"seconds", report.seconds}});
    if (ema) ema->swap(store);
    save_flow_model(o.out / "flows.safetensors", model);
    if (ema) ema->swap(store);
    result.epochs_done = report.epoch;
    result.val_loss = report.val_loss;
    if (callbacks.on_epoch) callbacks.on_epoch(report);
    const double minutes =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() / 60;
    if (o.max_minutes > 0 && minutes >= o.max_minutes) break;
  }
  result.complete = result.epochs_done >= epochs;
  return result;
}

}  // namespace umf::flow
