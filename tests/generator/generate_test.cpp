// UMF end to end at toy size: a tiny VAE and tiny flows, trained inside the test on two clips
// (a walk forward and a jump in place, from the corpus generator), must tell the two prompts
// apart: "walks forward" moves the pelvis forward, "jumps" lifts it. Also: the trainer's
// checkpoints resume to the same result, and generation is deterministic for a seed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "../common/test_paths.h"
#include "ema_check.h"
#include "errors.h"
#include "umf/generator/corpus/actions.h"
#include "umf/generator/corpus/build.h"
#include "umf/generator/corpus/locomotion.h"
#include "umf/generator/corpus/rig.h"
#include "umf/generator/data/corpus_io.h"
#include "umf/generator/flow/flow_trainer.h"
#include "umf/generator/generate.h"
#include "umf/generator/response_eval.h"
#include "umf/generator/text/vocab.h"
#include "umf/generator/vae/vae_train.h"
#include "umf/motion/error.h"
#include "umf/motion/metrics.h"

namespace umf::gen {
namespace {

namespace fs = std::filesystem;
constexpr int kRows = 40;  // feature rows per window: 41 frames at 30 fps

Scene one_person(Motion m, const std::string& caption) {
  Scene s;
  s.people.push_back(motion_crop(m, 0, kRows + 1));
  s.texts = {caption};
  return s;
}

Scene walk_clip() {
  corpus::LocomotionParams p;
  p.duration_s = 3.0;
  p.start_standing = false;
  nn::Rng rng(4);
  return one_person(corpus::locomotion_generate(p, rng).motion, "a person walks forward");
}

Scene jump_clip() {
  const corpus::Character c = corpus::character_make(1.0);
  corpus::ActionParams p;
  p.action = "jump";
  p.repetitions = 2;
  p.tempo = 1.3;
  nn::Rng rng(5);
  const std::vector<Pose> poses = corpus::action_generate(c, p, {}, rng);
  return one_person(corpus::motion_from_poses(c, poses, 30.0), "a person jumps");
}

text::VocabData toy_vocab_data() {
  text::VocabData d;
  d.dim = 8;
  d.words = {"a", "person", "walks", "forward", "jumps"};
  nn::Rng rng(9);
  d.vectors = nn::normals(d.words.size() * d.dim, rng);
  d.unknown.assign(d.dim, 0.f);
  return d;
}

vae::VaeConfig toy_vae_config() {
  vae::VaeConfig c;
  c.name = "toy";
  c.width = 64;
  c.layers = 1;
  c.heads = 2;
  c.ff = 128;
  c.dropout = 0.f;
  c.latent_tokens = 16;
  c.latent_dim = 8;
  c.max_frames = kRows;
  c.train.crop_frames = kRows;
  c.train.lr = 2e-3f;
  return c;
}

flow::FlowConfig toy_flow_config() {
  flow::FlowConfig c;
  c.name = "toy";
  c.prior_text.transformer = {32, 1, 2, 64, 0.f};
  c.prior_text.max_words = 8;
  c.response_text = c.prior_text;
  c.prior = {32, 3, 2, 64, 0.f};
  c.response = c.prior;
  c.adapter = {32, 1, 2, 64, 0.f};
  c.max_people = 4;
  c.train.batch = 4;
  c.train.lr = 2e-3f;
  c.train.epochs = 300;
  c.train.warmup_steps = 20;
  c.train.text_drop = 0.2f;
  return c;
}

struct ToyModel {
  fs::path dir;
  double vae_error_mm = 0;
  vae::VaeModel vae;
  flow::FlowModel flows;
  text::Vocab vocab;
};

// The VAE fitted to both clips (and their mirror images, each in its own window frame), then
// P-Flow trained by train_flow on a corpus folder of the two clips.
ToyModel train_toy_model() {
  ToyModel m;
  m.dir = test::scratch_dir();
  const fs::path corpus = m.dir / "corpus";
  data::corpus_write_clip(corpus, "walk", walk_clip(), nullptr);
  data::corpus_write_clip(corpus, "jump", jump_clip(), nullptr);
  data::corpus_append_split(corpus, "train", {"walk", "jump"});
  data::corpus_append_split(corpus, "val", {"walk", "jump"});
  text::vocab_write(m.dir / "toy.vocab", toy_vocab_data(), text::VocabDType::kF32);
  m.vocab = text::Vocab::load(m.dir / "toy.vocab");

  const vae::VaeConfig vc = toy_vae_config();
  const vae::SequenceSet clips = vae::load_sequences(corpus, "train", vc.fps, true);
  vae::VaeModel trained = vae::make_vae_model(vc, vae::window_feature_stats(clips, vc), true);
  vae::VaeTrainer trainer(trained);
  std::vector<const FeatureMatrix*> seqs;
  std::vector<vae::WindowFrame> frames;
  for (const auto* set : {&clips.sequences, &clips.mirrored})
    for (const FeatureMatrix& f : *set) {
      seqs.push_back(&f);
      frames.push_back(vae::window_frame(f, 0));
    }
  const vae::VaeBatch batch = vae::make_batch(seqs, std::vector<int64_t>(seqs.size(), 0),
                                              std::vector<int>(seqs.size(), kRows),
                                              trained.stats, &frames);
  for (int step = 0; step < 800; ++step) {
    nn::Rng rng(static_cast<uint64_t>(step));
    trainer.step(batch, vc.train.lr, rng);
  }
  m.vae_error_mm = vae::evaluate_vae(trained, clips).mean_mm();
  vae::save_vae_model(m.dir / "vae.safetensors", trained);
  m.vae = vae::load_vae_model(m.dir / "vae.safetensors");

  flow::FlowTrainOptions o;
  o.stage = flow::FlowStage::kPrior;
  o.data = corpus;
  o.out = m.dir / "pflow";
  o.vae = m.dir / "vae.safetensors";
  o.vocab = m.dir / "toy.vocab";
  o.config = toy_flow_config();
  flow::train_flow(o);
  m.flows = flow::load_flow_model(o.out / "flows.safetensors");
  return m;
}

const ToyModel& toy_model() {
  static const ToyModel m = train_toy_model();
  return m;
}

struct PelvisMotion {
  double forward_m = 0;  // displacement along the first frame's facing (W's +X), metres
  double rise_m = 0;     // highest pelvis height above its first frame's, metres
};

// Averaged over a few seeds.
PelvisMotion pelvis_motion(const ToyModel& m, const std::string& prompt) {
  PelvisMotion sum;
  constexpr int kSeeds = 4;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    GenerateOptions o;
    o.text = prompt;
    o.people = 1;
    o.seed = static_cast<uint64_t>(seed);
    o.budget.prior_steps = 20;
    o.foot_lock = false;  // what the flow made of the prompt (the clean-up: foot_lock_test.cpp)
    const Scene s = generate_scene(m.vae, m.flows, m.vocab, o);
    const Motion& p = s.people[0];
    const int64_t last = p.num_frames() - 1;
    sum.forward_m += (p.joint_d(last, 0) - p.joint_d(0, 0)).x() / kSeeds;
    double rise = 0;
    for (int64_t t = 0; t <= last; ++t) rise = std::max(rise, p.joint_d(t, 0).z() - p.joint_d(0, 0).z());
    sum.rise_m += rise / kSeeds;
  }
  return sum;
}

TEST(GenerateTest, TinyModelTellsWalkingFromJumping) {
  const ToyModel& m = toy_model();
  ASSERT_LT(m.vae_error_mm, 60.0) << "the toy VAE did not fit its two clips";
  const PelvisMotion walk = pelvis_motion(m, "a person walks forward");
  const PelvisMotion jump = pelvis_motion(m, "a person jumps");
  RecordProperty("walk_forward_m", std::to_string(walk.forward_m));
  RecordProperty("jump_forward_m", std::to_string(jump.forward_m));
  RecordProperty("walk_rise_m", std::to_string(walk.rise_m));
  RecordProperty("jump_rise_m", std::to_string(jump.rise_m));
  EXPECT_GT(walk.forward_m, 0.3);
  EXPECT_GT(walk.forward_m, jump.forward_m + 0.2);
  EXPECT_GT(jump.rise_m, walk.rise_m + 0.05);
}

TEST(GenerateTest, SameSeedSameSceneOtherSeedOtherScene) {
  const ToyModel& m = toy_model();
  GenerateOptions o;
  o.text = "a person walks forward";
  o.people = 1;
  o.seed = 3;
  const Scene a = generate_scene(m.vae, m.flows, m.vocab, o);
  const Scene b = generate_scene(m.vae, m.flows, m.vocab, o);
  EXPECT_EQ(a.people[0].p_W, b.people[0].p_W);
  o.seed = 4;
  EXPECT_NE(generate_scene(m.vae, m.flows, m.vocab, o).people[0].p_W, a.people[0].p_W);
}

// The split of the P-Flow steps over the pyramid's stages is the sampler's: another ratio,
// another scene; a ratio below 1 (more steps at full resolution) is refused.
TEST(GenerateTest, StageRatioSplitsThePFlowStepsAndIsChecked) {
  const ToyModel& m = toy_model();
  GenerateOptions o;
  o.text = "a person walks forward";
  o.people = 1;
  gen::GenerateStats two, four;
  o.budget.stage_ratio = 2;
  const Scene a = Generator(m.vae, m.flows, m.vocab).generate(o, &two);
  o.budget.stage_ratio = 4;
  const Scene b = Generator(m.vae, m.flows, m.vocab).generate(o, &four);
  EXPECT_NE(a.people[0].p_W, b.people[0].p_W);
  EXPECT_EQ(two.counts.prior_evaluations, four.counts.prior_evaluations);  // the same total
  EXPECT_LT(four.flops, two.flops);  // more of it at low resolution
  for (const double bad : {0.5, std::nan("")}) {
    o.budget.stage_ratio = bad;
    EXPECT_NE(
        test::error_of([&] { generate_scene(m.vae, m.flows, m.vocab, o); }).find("stage ratio"),
        std::string::npos);
  }
}

// Grounding puts the person's lowest joint over the motion at the corpus' toe height (the
// features' floor is the lowest joint, a standing toe base, 3.5 cm above the sole) and only
// moves it vertically (every person of a scene: FlowCliTest).
TEST(GenerateTest, GroundingPutsEachPersonsLowestJointAtTheToeHeight) {
  const ToyModel& m = toy_model();
  GenerateOptions o;
  o.text = "a person walks forward";
  o.people = 1;
  o.foot_lock = false;
  const Scene grounded = generate_scene(m.vae, m.flows, m.vocab, o);
  o.ground = false;
  const Scene raw = generate_scene(m.vae, m.flows, m.vocab, o);
  const Motion &g = grounded.people[0], &r = raw.people[0];
  EXPECT_NEAR(motion_lowest_z(g), kRestToeHeight_m, 1e-6);
  const float lift = g.p_W[2] - r.p_W[2];
  EXPECT_NEAR(lift, kRestToeHeight_m - motion_lowest_z(r), 1e-6);
  for (size_t i = 0; i < g.p_W.size(); ++i)
    ASSERT_NEAR(g.p_W[i] - r.p_W[i], i % 3 == 2 ? lift : 0.f, 1e-5) << i;
}

// The bundled model's walk: the contact clean-up leaves no toe base that slides while it is
// within 5 cm of the floor (the joints' foot skating; umf score's, on the retargeted
// humanoid, is in docs/BENCHMARKS.md), where the decoded walk slides centimetres per frame.
TEST(GenerateTest, BundledWalkKeepsItsPlantedFeetStill) {
  const auto models = std::filesystem::path(UMF_SOURCE_DIR) / "models";
  const vae::VaeModel vae = vae::load_vae_model(models / "umf-small/vae.safetensors");
  const flow::FlowModel flows = flow::load_flow_model(models / "umf-small/flows.safetensors");
  const text::Vocab vocab = text::Vocab::load(test::bundled_vocab_path());
  GenerateOptions o;
  o.text = "a person walks forward.";
  o.people = 1;
  const Motion clean = generate_scene(vae, flows, vocab, o).people[0];
  o.foot_lock = false;
  const Motion raw = generate_scene(vae, flows, vocab, o).people[0];
  const MotionMetrics before = motion_metrics(raw), after = motion_metrics(clean);
  EXPECT_GT(before.skate_mm, 5.0);
  EXPECT_LT(after.skate_mm, 0.05 * before.skate_mm);
  EXPECT_GT(after.skate_samples, 60);  // the feet are planted, not lifted out of the measure
  // it still walks: the pelvis' path is the decoded one (within 5 cm of its 4.7 m: a glide on
  // both feet in a double support is held back)
  EXPECT_GT(raw.joint(raw.num_frames() - 1, kPelvis).x() - raw.joint(0, kPelvis).x(), 3.0);
  EXPECT_NEAR(clean.joint(clean.num_frames() - 1, kPelvis).x(),
              raw.joint(raw.num_frames() - 1, kPelvis).x(), 0.05);
}

// A clip shorter than a window is left out of the flows' latent set, or with
// hold_short_clips held at its last frame to fill one window; one shorter than half a window is
// left out either way.
TEST(GenerateTest, ShortClipsAreHeldAtTheirLastFrameWhenAsked) {
  const ToyModel& m = toy_model();
  const fs::path corpus = test::scratch_dir() / "short_corpus";
  const Scene walk = walk_clip();
  const auto cut = [&](int64_t frames) {
    Scene s = walk;
    s.people[0] = motion_crop(walk.people[0], 0, frames);
    return s;
  };
  data::corpus_write_clip(corpus, "full", walk, nullptr);
  data::corpus_write_clip(corpus, "short", cut(kRows * 3 / 4), nullptr);  // 1 s of 1.33
  data::corpus_write_clip(corpus, "tiny", cut(kRows / 3), nullptr);       // under half
  data::corpus_append_split(corpus, "train", {"full", "short", "tiny"});
  const flow::LatentSet left = flow::encode_latent_set(m.vae, corpus, "train", false, false);
  const flow::LatentSet held = flow::encode_latent_set(m.vae, corpus, "train", false, true);
  EXPECT_EQ(left.short_clips, 2);
  EXPECT_EQ(left.held_clips, 0);
  EXPECT_EQ(held.short_clips, 1);
  EXPECT_EQ(held.held_clips, 1);
  ASSERT_EQ(held.windows.size(), left.windows.size() + 1);  // the short clip's one window
  EXPECT_EQ(held.windows.back().clip, 1u);
  EXPECT_EQ(held.captions.size(), 2u);
  for (const float z : held.windows.back().z) ASSERT_TRUE(std::isfinite(z));
}

// Three walkers side by side, 1 m apart (scene order: right, middle, left): of the three windows
// (one per leader) only the leftmost person's is a leader in S-Flow's spatial order, and its
// others follow nearest first; in the mirror image the line's leftmost is the other end.
TEST(GenerateTest, ALineOfWalkersIsLedByItsLeftmostInTheSpatialOrder) {
  const ToyModel& m = toy_model();
  const fs::path corpus = test::scratch_dir() / "line_corpus";
  Scene line = walk_clip();
  const Motion walker = line.people[0];
  line.people.clear();
  for (const float y_m : {-1.f, 0.f, 1.f}) {  // +Y: the walkers' left
    Motion moved = walker;
    for (size_t i = 1; i < moved.p_W.size(); i += 3) moved.p_W[i] += y_m;
    line.people.push_back(moved);
  }
  line.texts = {"three people walk side by side"};
  data::corpus_write_clip(corpus, "line", line, nullptr);
  data::corpus_append_split(corpus, "train", {"line"});
  const flow::LatentSet set = flow::encode_latent_set(m.vae, corpus, "train", true);
  ASSERT_EQ(set.windows.size(), 6u);  // one start, three leaders, the clip and its mirror image
  // window k leads with scene person k, the others after it in scene order
  const std::vector<bool> leaders = {false, false, true, true, false, false};
  for (int k = 0; k < 6; ++k) EXPECT_EQ(set.windows[k].spatial_leader, leaders[k]) << k;
  // from the left end (scene 2): the middle (scene 1, window person 2), then the right end
  EXPECT_EQ(set.windows[2].spatial_order, (std::vector<int>{2, 1}));
  // mirrored, from scene person 0: the middle (window person 1), then scene person 2
  EXPECT_EQ(set.windows[3].spatial_order, (std::vector<int>{1, 2}));

  // what S-Flow trains on: in the spatial order the leaders' windows only, so ordered; in the
  // random order every window, the others in the window's order or shuffled
  using flow::ResponseOrder;
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(flow::response_window(set.windows[k], ResponseOrder::kSpatial), leaders[k]) << k;
    EXPECT_TRUE(flow::response_window(set.windows[k], ResponseOrder::kRandom)) << k;
  }
  EXPECT_EQ(flow::response_persons(set.windows[2], ResponseOrder::kSpatial, nullptr),
            (std::vector<int>{0, 2, 1}));
  EXPECT_EQ(flow::response_persons(set.windows[2], ResponseOrder::kRandom, nullptr),
            (std::vector<int>{0, 1, 2}));
  nn::Rng rng(1);
  std::set<std::vector<int>> shuffled;
  for (int i = 0; i < 20; ++i)
    shuffled.insert(flow::response_persons(set.windows[2], ResponseOrder::kRandom, &rng));
  EXPECT_EQ(shuffled, (std::set<std::vector<int>>{{0, 1, 2}, {0, 2, 1}}));
}

// P-Flow training on the toy model's corpus and VAE, for `epochs`.
// Every weight of a store, in order.
std::vector<float> values_of(const nn::ParamStore& store) {
  return std::vector<float>(store.values(), store.values() + store.buffer_numel());
}

flow::FlowTrainOptions toy_prior_options(const ToyModel& m, int epochs) {
  flow::FlowTrainOptions o;
  o.stage = flow::FlowStage::kPrior;
  o.data = m.dir / "corpus";
  o.vae = m.dir / "vae.safetensors";
  o.vocab = m.dir / "toy.vocab";
  o.config = toy_flow_config();
  o.config.train.epochs = epochs;
  return o;
}

// The same run straight into `whole`, and into `chunks` in two (stopped after its first epoch,
// then resumed).
void train_whole_and_in_chunks(flow::FlowTrainOptions o, const fs::path& whole,
                               const fs::path& chunks) {
  o.out = whole;
  EXPECT_TRUE(flow::train_flow(o).complete);
  o.out = chunks;
  o.max_minutes = 1e-9;
  EXPECT_FALSE(flow::train_flow(o).complete);
  o.resume = true;
  o.max_minutes = 0;
  EXPECT_EQ(flow::train_flow(o).epochs_done, o.config.train.epochs);
}

TEST(GenerateTest, ResumedFlowTrainingEqualsAnUninterruptedRun) {
  const ToyModel& m = toy_model();
  flow::FlowTrainOptions o = toy_prior_options(m, 6);
  train_whole_and_in_chunks(o, m.dir / "whole", m.dir / "chunks");
  const flow::FlowModel whole = flow::load_flow_model(m.dir / "whole" / "flows.safetensors");
  const flow::FlowModel chunks = flow::load_flow_model(m.dir / "chunks" / "flows.safetensors");
  EXPECT_EQ(values_of(whole.prior.store), values_of(chunks.prior.store));
  // the same run again without --resume is refused: it would overwrite the checkpoint
  o.out = m.dir / "chunks";
  EXPECT_THROW(flow::train_flow(o), Error);
}

// With train.ema the model file holds the average, the checkpoint both the last weights and the
// average, and a resumed run still equals an uninterrupted one.
TEST(GenerateTest, FlowTrainingWithAnEmaSavesTheAverageAndResumesExactly) {
  const ToyModel& m = toy_model();
  flow::FlowTrainOptions o = toy_prior_options(m, 4);
  o.config.train.ema = 0.9f;
  train_whole_and_in_chunks(o, m.dir / "ema_whole", m.dir / "ema_chunks");

  const flow::FlowModel whole = flow::load_flow_model(m.dir / "ema_whole" / "flows.safetensors");
  EXPECT_EQ(whole.config.train.ema, 0.9f);
  EXPECT_EQ(
      values_of(whole.prior.store),
      values_of(flow::load_flow_model(m.dir / "ema_chunks" / "flows.safetensors").prior.store));
  // the checkpoint's own weights are the last step's, its "ema." tensors the file's
  test::expect_model_holds_the_average(whole.prior.store,
                                       m.dir / "ema_whole" / "checkpoint.safetensors");
}

// A small multi-person corpus in dir, a toy VAE trained on it for an epoch and the toy
// vocabulary: P-Flow options for two epochs (S-Flow's: two too) on them, no --out yet.
flow::FlowTrainOptions small_multi_person_setup(const fs::path& dir) {
  corpus::CorpusBuildOptions corpus;
  corpus.out = dir / "corpus";
  corpus.clips = 8;
  corpus.seed = 5;
  corpus.max_people = 3;
  corpus.threads = 1;
  corpus::corpus_build(corpus);
  vae::VaeTrainOptions v;
  v.data = corpus.out;
  v.out = dir / "vae";
  v.config = toy_vae_config();
  v.config.train.epochs = 1;
  v.eval_sequences = 0;
  vae::train_vae(v);
  text::vocab_write(dir / "toy.vocab", toy_vocab_data(), text::VocabDType::kF32);

  flow::FlowTrainOptions o;
  o.stage = flow::FlowStage::kPrior;
  o.data = corpus.out;
  o.vae = v.out / "vae.safetensors";
  o.vocab = dir / "toy.vocab";
  o.config = toy_flow_config();
  o.config.train.epochs = 2;
  o.config.train.response_epochs = 2;
  return o;
}

// P-Flow into dir/pflow, then S-Flow on it into dir/sflow (o is left at S-Flow's options);
// true when both finished.
bool train_both_flows(flow::FlowTrainOptions& o, const fs::path& dir) {
  o.stage = flow::FlowStage::kPrior;
  o.out = dir / "pflow";
  if (!flow::train_flow(o).complete) return false;
  o.stage = flow::FlowStage::kResponse;
  o.prior_flows = dir / "pflow" / "flows.safetensors";
  o.out = dir / "sflow";
  return flow::train_flow(o).complete;
}

float largest_difference(const std::vector<float>& a, const std::vector<float>& b) {
  float d = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return a.size() == b.size() ? d : INFINITY;
}

// Both stages fine-tuned from trained flows (init) start from that file's weights: at a vanishing
// learning rate they end where it was, where fresh runs of another seed do not; a flows file of
// another network, and an S-Flow start from a file without one, are refused.
TEST(GenerateTest, FineTunedFlowsStartFromTheFlowsGiven) {
  const fs::path dir = test::scratch_dir();
  flow::FlowTrainOptions o = small_multi_person_setup(dir);
  ASSERT_TRUE(train_both_flows(o, dir));
  const fs::path base_file = dir / "sflow" / "flows.safetensors";
  const flow::FlowModel base = flow::load_flow_model(base_file);

  o.config.train.lr = 1e-8f;
  o.config.train.seed = 7;  // a fresh run's weights differ from the base's
  o.init = base_file;
  o.stage = flow::FlowStage::kPrior;
  o.out = dir / "pflow_tuned";
  ASSERT_TRUE(flow::train_flow(o).complete);
  const flow::FlowModel prior_tuned = flow::load_flow_model(o.out / "flows.safetensors");
  EXPECT_LT(largest_difference(values_of(prior_tuned.prior.store), values_of(base.prior.store)),
            1e-4f);
  o.stage = flow::FlowStage::kResponse;
  o.prior_flows = dir / "pflow_tuned" / "flows.safetensors";
  o.out = dir / "sflow_tuned";
  ASSERT_TRUE(flow::train_flow(o).complete);
  const flow::FlowModel tuned = flow::load_flow_model(o.out / "flows.safetensors");
  EXPECT_LT(largest_difference(values_of(tuned.response.store), values_of(base.response.store)),
            1e-4f);

  o.init.clear();
  o.out = dir / "sflow_fresh";
  ASSERT_TRUE(flow::train_flow(o).complete);
  const flow::FlowModel fresh = flow::load_flow_model(o.out / "flows.safetensors");
  EXPECT_GT(largest_difference(values_of(fresh.response.store), values_of(base.response.store)),
            1e-2f);

  o.init = dir / "pflow" / "flows.safetensors";  // a P-Flow only
  o.out = dir / "sflow_from_pflow";
  EXPECT_NE(test::error_of([&] { flow::train_flow(o); }).find("holds no trained S-Flow"),
            std::string::npos);
  o.init = base_file;
  o.stage = flow::FlowStage::kPrior;
  o.config.prior.width = 64;
  o.out = dir / "other";
  EXPECT_NE(test::error_of([&] { flow::train_flow(o); }).find("another network"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "other" / "checkpoint.safetensors"));
}

// An S-Flow fine-tuned with the context as an input (FlowConfig::context_input) from flows
// without it starts as that network: its input weights for the state are the start's, those for
// the context zero (at a vanishing learning rate they stay so), everything else the start's.
TEST(GenerateTest, AnSFlowGainsTheContextAsAnInputFromItsStart) {
  const fs::path dir = test::scratch_dir();
  flow::FlowTrainOptions o = small_multi_person_setup(dir);
  o.config.train.lr = 1e-8f;  // S-Flow keeps P-Flow's training settings
  ASSERT_TRUE(train_both_flows(o, dir));
  const flow::FlowModel base = flow::load_flow_model(o.out / "flows.safetensors");
  o.init = o.out / "flows.safetensors";
  o.config.context_input = true;
  o.out = dir / "sflow_context";
  ASSERT_TRUE(flow::train_flow(o).complete);
  const flow::FlowModel tuned = flow::load_flow_model(o.out / "flows.safetensors");
  EXPECT_TRUE(tuned.config.context_input);
  const nn::ParamStore& a = tuned.response.store;
  const nn::ParamStore& b = base.response.store;
  const int R = tuned.latent_dim;
  for (int i = 0; i < a.size(); ++i) {
    const int j = b.find(a.name(i));
    ASSERT_GE(j, 0) << a.name(i);
    if (a.name(i) != "sflow.latent_in.weight") {
      EXPECT_LT(largest_difference({a.value(i), a.value(i) + a.numel(i)},
                                   {b.value(j), b.value(j) + b.numel(j)}),
                1e-4f)
          << a.name(i);
      continue;
    }
    ASSERT_EQ(a.shape(i)[1], 3 * R);
    float state = 0, context = 0;
    for (int64_t r = 0; r < a.shape(i)[0]; ++r)
      for (int k = 0; k < 3 * R; ++k) {
        const float v = a.value(i)[r * 3 * R + k];
        if (k < 2 * R)
          state = std::max(state, std::abs(v - b.value(j)[r * 2 * R + k]));
        else
          context = std::max(context, std::abs(v));
      }
    EXPECT_LT(state, 1e-4f);
    EXPECT_LT(context, 1e-4f);
  }
  // P-Flow is the file's, bit for bit
  EXPECT_EQ(values_of(tuned.prior.store), values_of(base.prior.store));
}

// S-Flow's network is its own choice on a trained P-Flow: one without a Context Adapter (the
// context the persons' mean) and with the context as an input trains on a P-Flow trained with
// the adapter, keeps that P-Flow bit for bit, and generates; P-Flow's training settings are
// still the file's, all but its length: a P-Flow run shortened on the command line (`umf
// train pflow --epochs`) pairs with its config file as it is (once refused, with two equal
// summaries in the error).
TEST(GenerateTest, AnSFlowOfItsOwnNetworkTrainsOnATrainedPFlow) {
  const fs::path dir = test::scratch_dir();
  flow::FlowTrainOptions o = small_multi_person_setup(dir);
  o.out = dir / "pflow";
  const int config_epochs = o.config.train.epochs;
  o.config.train.epochs = config_epochs - 1;  // --epochs
  ASSERT_TRUE(flow::train_flow(o).complete);
  o.config.train.epochs = config_epochs;
  o.stage = flow::FlowStage::kResponse;
  o.prior_flows = dir / "pflow" / "flows.safetensors";
  o.out = dir / "sflow";
  o.config.context_adapter = false;
  o.config.context_input = true;
  ASSERT_TRUE(flow::train_flow(o).complete);
  const flow::FlowModel prior = flow::load_flow_model(o.prior_flows);
  const flow::FlowModel both = flow::load_flow_model(o.out / "flows.safetensors");
  EXPECT_FALSE(both.config.context_adapter);
  EXPECT_TRUE(both.config.context_input);
  EXPECT_EQ(values_of(both.prior.store), values_of(prior.prior.store));
  for (const auto& t : both.response.store.value_views(""))
    EXPECT_EQ(t.name.find("sflow.context."), std::string::npos) << t.name;
  const vae::VaeModel vae = vae::load_vae_model(o.vae);
  const text::Vocab vocab = text::Vocab::load(o.vocab);
  GenerateOptions g;
  g.text = "three people walk";
  g.people = 3;
  g.budget.prior_steps = 6;
  g.budget.response_steps = 2;
  EXPECT_EQ(generate_scene(vae, both, vocab, g).num_people(), 3);
  o.config.train.lr *= 2;
  o.out = dir / "other_lr";
  EXPECT_NE(test::error_of([&] { flow::train_flow(o); }).find("other settings than the config"),
            std::string::npos);
}

// The shared-backbone ablation end to end on a small multi-person corpus: P-Flow trains as
// always, S-Flow's training then moves the backbone both run on (and has none of its own), and
// the model generates several people.
TEST(GenerateTest, SharedBackboneTrainsBothFlowsAndGenerates) {
  const fs::path dir = test::scratch_dir();
  flow::FlowTrainOptions o = small_multi_person_setup(dir);
  o.config.shared_backbone = true;
  ASSERT_TRUE(train_both_flows(o, dir));

  const flow::FlowModel before = flow::load_flow_model(o.prior_flows);
  const flow::FlowModel after = flow::load_flow_model(o.out / "flows.safetensors");
  EXPECT_TRUE(after.config.shared_backbone);
  EXPECT_EQ(after.response.store.size(), 0);  // everything is in P-Flow's store
  EXPECT_EQ(after.response.net.backbone.norm.w, after.prior.net.backbone.norm.w);
  const nn::ParamStore& p0 = before.prior.store;
  const nn::ParamStore& p1 = after.prior.store;
  int backbone_moved = 0, sflow_moved = 0;
  for (int i = 0; i < p1.size(); ++i) {
    EXPECT_NE(p1.name(i).rfind("sflow.backbone.", 0), 0u) << p1.name(i);
    const bool moved = !std::equal(p1.value(i), p1.value(i) + p1.numel(i), p0.value(i));
    if (p1.name(i).rfind("pflow.backbone.", 0) == 0) backbone_moved += moved;
    if (p1.name(i).rfind("sflow.", 0) == 0) sflow_moved += moved;
  }
  EXPECT_GT(backbone_moved, 10);
  EXPECT_GT(sflow_moved, 10);

  const vae::VaeModel vae = vae::load_vae_model(o.vae);
  const text::Vocab vocab = text::Vocab::load(o.vocab);
  GenerateOptions g;
  g.text = "three people walk";
  g.people = 3;
  g.seed = 2;
  g.budget.prior_steps = 6;
  g.budget.response_steps = 2;
  const Scene s = generate_scene(vae, after, vocab, g);
  ASSERT_EQ(s.num_people(), 3);
  for (const Motion& m : s.people)
    for (int64_t t = 0; t < m.num_frames(); ++t)
      ASSERT_TRUE(m.joint_d(t, 0).allFinite()) << t;
  EXPECT_EQ(generate_scene(vae, after, vocab, g).people[2].p_W, s.people[2].p_W);
}

// An S-Flow trained in the spatial order keeps it in its file, and is evaluated on its leaders'
// windows only (those it trained on), where a random-order one is evaluated on every window.
TEST(GenerateTest, ASpatialOrderSFlowTrainsAndIsEvaluatedOnItsLeadersWindows) {
  const fs::path dir = test::scratch_dir();
  flow::FlowTrainOptions o = small_multi_person_setup(dir);
  o.config.response_order = flow::ResponseOrder::kSpatial;
  ASSERT_TRUE(train_both_flows(o, dir));
  const flow::FlowModel flows = flow::load_flow_model(o.out / "flows.safetensors");
  EXPECT_EQ(flows.config.response_order, flow::ResponseOrder::kSpatial);
  const vae::VaeModel vae = vae::load_vae_model(o.vae);
  const text::Vocab vocab = text::Vocab::load(o.vocab);
  const flow::LatentSet set = flow::encode_latent_set(vae, o.data, "train", false);
  int multi = 0, leading = 0;
  for (const flow::LatentWindow& w : set.windows) {
    multi += w.persons >= 2;
    leading += w.persons >= 2 && w.spatial_leader;
  }
  ASSERT_GT(leading, 0);
  ASSERT_LT(leading, multi) << "the small corpus has no group with a person off to one side";
  ResponseEvalOptions options;
  options.budget.response_steps = 2;
  options.max_responders = 1;
  EXPECT_EQ(evaluate_responses(vae, flows, vocab, set, options).windows, leading);
  flow::FlowModel random = flow::load_flow_model(o.out / "flows.safetensors");
  random.config.response_order = flow::ResponseOrder::kRandom;
  EXPECT_EQ(evaluate_responses(vae, random, vocab, set, options).windows, multi);
}

// An S-Flow trained from a noisy reaction start (FlowConfig::response_start_noise) keeps it in
// its file and samples with it; evaluate_responses counts every responder of every window once
// per seed, finds the data's own closest approach, is deterministic, and refuses flows without
// an S-Flow.
TEST(GenerateTest, ResponsesFromANoisyStartAreEvaluatedOnKnownData) {
  const fs::path dir = test::scratch_dir();
  flow::FlowTrainOptions o = small_multi_person_setup(dir);
  o.config.response_start_noise = 1.f;
  ASSERT_TRUE(train_both_flows(o, dir));
  const flow::FlowModel flows = flow::load_flow_model(o.out / "flows.safetensors");
  EXPECT_EQ(flows.config.response_start_noise, 1.f);
  EXPECT_EQ(flow::flow_nets(flows).response_start_noise, 1.f);
  const vae::VaeModel vae = vae::load_vae_model(o.vae);
  const text::Vocab vocab = text::Vocab::load(o.vocab);
  const flow::LatentSet set = flow::encode_latent_set(vae, o.data, "train", false);

  ResponseEvalOptions options;
  options.seeds = {1, 2};
  options.budget.response_steps = 2;
  options.max_responders = 1;
  const ResponseEvalFigures f = evaluate_responses(vae, flows, vocab, set, options);
  int windows = 0;
  double closest_data = 0;  // the second person to the first, over the frames
  for (const flow::LatentWindow& w : set.windows) {
    if (w.persons < 2) continue;
    ++windows;
    const size_t PR = static_cast<size_t>(set.P) * set.R;
    const Scene s = decode_people(
        vae, {{w.z.begin(), w.z.begin() + PR}, {w.z.begin() + PR, w.z.begin() + 2 * PR}},
        set.frames, {false, false});
    double closest = INFINITY;
    for (int64_t t = 0; t < s.num_frames(); ++t)
      closest = std::min(closest,
                         (s.people[1].joint_d(t, 0) - s.people[0].joint_d(t, 0)).head<2>().norm());
    closest_data += closest;
  }
  ASSERT_GT(windows, 0) << "the small corpus has no multi-person window";
  EXPECT_EQ(f.windows, windows);
  EXPECT_EQ(f.responders, 2 * windows);
  EXPECT_NEAR(f.closest_data_m, closest_data / windows, 1e-6);
  EXPECT_GE(f.overlap_model, 0.0);
  EXPECT_LE(f.overlap_model, 1.0);
  EXPECT_TRUE(std::isfinite(f.closest_model_m) && std::isfinite(f.latent_rmse));
  EXPECT_GT(f.latent_rmse, 0.0);
  const ResponseEvalFigures again = evaluate_responses(vae, flows, vocab, set, options);
  EXPECT_EQ(again.closest_model_m, f.closest_model_m);
  EXPECT_EQ(again.latent_rmse, f.latent_rmse);

  EXPECT_GT(f.latent_spread, 0.0);
  // the windows of one kind of clip: fewer, sampled with a caption of that kind
  std::string kind;
  for (const flow::LatentWindow& w : set.windows)
    if (w.persons > 1 && kind.empty()) kind = set.captions[w.clip].front().substr(0, 12);
  options.caption_contains = kind;
  const ResponseEvalFigures some = evaluate_responses(vae, flows, vocab, set, options);
  EXPECT_GT(some.windows, 0);
  EXPECT_LE(some.windows, f.windows);
  options.caption_contains = "no caption has this";
  EXPECT_NE(test::error_of([&] {
              evaluate_responses(vae, flows, vocab, set, options);
            }).find("with a caption containing 'no caption has this'"),
            std::string::npos);
  options.caption_contains.clear();

  const flow::FlowModel prior_only = flow::load_flow_model(o.prior_flows);
  EXPECT_NE(test::error_of([&] {
              evaluate_responses(vae, prior_only, vocab, set, options);
            }).find("no trained S-Flow"),
            std::string::npos);
}

// With several S-Flow draws per further person, the second person is the paper's single draw
// when that keeps kOverlapPelvis_m from the first, else a draw that comes no closer; one draw
// is the paper's sampling exactly; no draw at all is refused.
TEST(GenerateTest, ResponseCandidatesKeepThePeopleApart) {
  const fs::path dir = test::scratch_dir();
  flow::FlowTrainOptions o = small_multi_person_setup(dir);
  ASSERT_TRUE(train_both_flows(o, dir));
  const flow::FlowModel flows = flow::load_flow_model(o.out / "flows.safetensors");
  const vae::VaeModel vae = vae::load_vae_model(o.vae);
  const text::Vocab vocab = text::Vocab::load(o.vocab);
  GenerateOptions g;
  g.text = "two people walk";
  g.people = 3;
  g.ground = g.foot_lock = false;  // the pelvis as decoded, which the draws are judged on
  g.budget.prior_steps = 6;
  g.budget.response_steps = 2;
  g.response_candidates = 1;
  const Scene single = generate_scene(vae, flows, vocab, g);
  nn::Rng rng(g.seed);
  const auto latents = flow::sample_people(
      flow::flow_nets(flows), flow::encode_condition(flows, vocab, g.text), 3, g.budget, rng);
  const Scene paper = decode_people(vae, latents, vae.config.train.crop_frames, {false, false});
  for (int n = 0; n < 3; ++n) EXPECT_EQ(single.people[n].p_W, paper.people[n].p_W) << n;

  g.response_candidates = 8;
  const Scene picked = generate_scene(vae, flows, vocab, g);
  EXPECT_EQ(picked.people[0].p_W, single.people[0].p_W);  // P-Flow's person is the same
  const auto closest = [](const Scene& s) {
    return closest_approach(pelvis_path_xy(s.people[1]), {pelvis_path_xy(s.people[0])});
  };
  if (closest(single) >= kOverlapPelvis_m)
    EXPECT_EQ(picked.people[1].p_W, single.people[1].p_W);
  else
    EXPECT_GE(closest(picked), closest(single));
  EXPECT_EQ(generate_scene(vae, flows, vocab, g).people[2].p_W, picked.people[2].p_W);

  g.response_candidates = 0;
  EXPECT_NE(
      test::error_of([&] { generate_scene(vae, flows, vocab, g); }).find("--response-candidates 0"),
      std::string::npos);
}

// closest_approach: the least distance over the frames to any other path.
TEST(GenerateTest, ClosestApproachIsTheLeastDistanceToAnyOther) {
  const std::vector<Eigen::Vector2d> a = {{0, 0}, {1, 0}, {2, 0}};
  const std::vector<Eigen::Vector2d> b = {{0, 3}, {1, 1}, {2, 2}}, c = {{5, 0}, {5, 0}, {4, 0}};
  EXPECT_DOUBLE_EQ(closest_approach(a, {b}), 1.0);
  EXPECT_DOUBLE_EQ(closest_approach(a, {c}), 2.0);
  EXPECT_DOUBLE_EQ(closest_approach(a, {c, b}), 1.0);
  EXPECT_EQ(closest_approach(a, {}), INFINITY);
}

}  // namespace
}  // namespace umf::gen
