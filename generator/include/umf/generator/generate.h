// Text to N people's motion with a trained UMF model: the prompt through both text heads, one
// P-Flow pass for the first person, one S-Flow pass for each further person (sampler.h), every
// latent decoded by the VAE, and the features turned into joint positions in the world frame W
// (Z-up, ground z = 0, metres). The latents live in the first person's window frame (flow_data.h),
// so the first person starts with its pelvis above the origin facing +X (W's forward; the
// features' +Z), and everyone else is placed relative to it as in the training data.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "umf/generator/corpus/rig.h"
#include "umf/generator/flow/flow_model.h"
#include "umf/generator/flow/sampler.h"
#include "umf/generator/text/vocab.h"
#include "umf/generator/vae/vae_model.h"
#include "umf/motion/motion.h"

namespace umf::gen {

struct GenerateOptions {
  std::string text;
  int people = 2;             // N, 1 .. the flows' max_people
  uint64_t seed = 1;
  double seconds = 0;         // duration; 0: the VAE's training window (its longest)
  bool ground = true;         // each person's lowest joint over the motion at the toe height
  bool foot_lock = true;      // clean foot contacts (decode_people, foot_lock.h)
  // S-Flow samples drawn for each further person, at most: the first whose pelvis keeps
  // kOverlapPelvis_m from every person before it over the whole motion is taken, else the one
  // that comes least close (1: every person's first sample, as the paper samples). Why: S-Flow
  // puts about a quarter of its responders on another person's spot (docs/BENCHMARKS.md,
  // "S-Flow's placement"), and two bodies in one place is what a scene cannot have. A person
  // placed well at the first draw costs nothing more; 8 draws at most cost 8 S-Flow passes and
  // decodings of that person.
  int response_candidates = 8;
  flow::SamplerBudget budget;
};

struct GenerateStats {
  flow::SamplerCounts counts;
  double flops = 0;  // matrix-product FLOPs of the whole sample (flows and decoding)
};

// The model's longest motion, seconds (the VAE's training window).
double max_seconds(const vae::VaeModel& vae);

// A VAE and flows checked once to belong together (the flows' record of the VAE's weights
// fingerprint: hashing a umf-release VAE takes about a third of a second, too much for every
// sample), with the word vectors. It refers to the three: they must outlive it.
class Generator {
 public:
  // Throws umf::Error when the flows were trained on another VAE's latents.
  Generator(const vae::VaeModel& vae, const flow::FlowModel& flows, const text::Vocab& vocab);

  // Throws umf::Error naming the problem: N out of range, a duration the VAE was not trained
  // for, or flows not trained for N (S-Flow is needed when N > 1).
  // One sample at a time: calls from several threads take turns.
  Scene generate(const GenerateOptions& options, GenerateStats* stats = nullptr) const;

 private:
  // The decoder's activations kept between samples: allocating them afresh for every sample
  // (pages faulted in and zeroed) took about a third of a umf-release person's decoding.
  struct Workspace {
    std::mutex mutex;
    vae::VaeActs decode;
  };
  const vae::VaeModel& vae_;
  const flow::FlowModel& flows_;
  const text::Vocab& vocab_;
  std::unique_ptr<Workspace> workspace_ = std::make_unique<Workspace>();
};

// One scene: Generator(vae, flows, vocab).generate(options, stats).
Scene generate_scene(const vae::VaeModel& vae, const flow::FlowModel& flows,
                     const text::Vocab& vocab, const GenerateOptions& options,
                     GenerateStats* stats = nullptr);

// What decode_people does to each decoded person.
struct DecodeOptions {
  // Lift or lower the person so that its lowest joint over the whole motion is at
  // kRestToeHeight_m: the features put the training clips' floor at their lowest joint
  // (canonical_frame), which is a standing foot's toe base, and in the corpus that toe base is
  // 3.5 cm above the floor its sole stands on (corpus/rig.h). Without this a latent a little off
  // the data would sink or lift a standing person by a centimetre or two.
  bool ground = true;
  // Then put the person on one rigid skeleton (motion_rigidify: the decoder's bones stretch by
  // centimetres from frame to frame, which a humanoid cannot follow) and clean the foot
  // contacts (foot_lock.h): a person hovering longer than kMaxFlight_s, or off the floor longer
  // than its pelvis' rise would let it fall, is brought down to the floor (a jump decoded slowed
  // down keeps the flight a throw to its apex makes); a toe base lower than
  // 5 cm above kRestToeHeight_m and slower than 0.95 m/s or than its pelvis
  // (kContactToePelvisSpeed) is planted (a body gliding on both planted feet is first held
  // back) and held at one spot with its toe base at kRestToeHeight_m; between two contacts the
  // foot lifts, travels clear of the floor (toe base at kSwingToeClearance_m or higher) and is
  // set down. The decoded contact labels are not needed: the decoded feet say where they rest.
  // Without grounding the decoded heights are kept: the feet are then only held in place where
  // the labels say so.
  bool foot_lock = true;
};

// A flat foot's toe base above the floor in the training corpus; the least height of a
// travelling foot's toe base (its sole 3 cm clear of the floor); a planted foot is slower than
// its pelvis (in a walk or a run the swinging foot is faster than the body, the standing one
// slower); the longest a person stays off the floor (a run's flight is about 0.1 s; the
// corpus' highest jump, 0.25 m at the tallest character, flies 2 sqrt(2 g h) / g = 0.45 s).
inline constexpr double kRestToeHeight_m = corpus::kToeHeight_m;
inline constexpr double kSwingToeClearance_m = 0.065;
inline constexpr double kContactToePelvisSpeed = 1.0;
inline constexpr double kMaxFlight_s = 0.5;

// Closer than this to another person's pelvis (horizontally), two bodies overlap: about two hip
// widths. A hug's pair stands 0.42-0.47 m apart in the corpus.
inline constexpr double kOverlapPelvis_m = 0.3;

// A decoded person's pelvis over the motion, horizontal (x, y) in W, metres.
std::vector<Eigen::Vector2d> pelvis_path_xy(const Motion& person);

// The least distance over the frames from `person` to any of `others` (the same frame count),
// metres; infinity when there are no others.
double closest_approach(const std::vector<Eigen::Vector2d>& person,
                        const std::vector<std::vector<Eigen::Vector2d>>& others);

// One latent (P, R) -> its person's features (rows, kFeatureDim), denormalised, through `acts`
// (reused between calls: its buffers are then already sized).
FeatureMatrix decode_features(const vae::VaeModel& vae, const std::vector<float>& latent, int rows,
                              vae::VaeActs& acts, nn::FlopCounter* flops = nullptr);

// Decoded features -> the person's joints in W at `fps`, grounded and with the feet locked as
// `options` say (decode_people's second half).
Motion person_from_features(const FeatureMatrix& features, double fps,
                            const DecodeOptions& options);

// The latents -> the scene (people's joints in W at the VAE's frame rate), `rows` feature rows
// each (rows + 1 frames), grounded and with the feet locked as `options` say.
// One person at a time through `workspace` (reused between calls when given: its buffers are
// then already sized).
Scene decode_people(const vae::VaeModel& vae, const std::vector<std::vector<float>>& latents,
                    int rows, const DecodeOptions& options, nn::FlopCounter* flops = nullptr,
                    vae::VaeActs* workspace = nullptr);

}  // namespace umf::gen
