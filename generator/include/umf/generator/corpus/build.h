// Building a whole procedural corpus: the mix of clip kinds per number of people, and the
// parallel writer of the dataset folder (layout in umf/generator/data/corpus_io.h).
//
// Clip i of a corpus with seed S is generated from clip_seed(S, i) alone (clips.h) and gets the
// id corpus_clip_id(i), so a corpus is byte-identical for a seed whatever the thread count, and
// its first k clips are those of any larger corpus with the same seed and people range.
//
// The mix (renormalised over the people range asked for):
//   N = 1  40 %  locomotion 45 %, in-place actions 35 %, sequences of locomotion and actions 20 %
//   N = 2  35 %  every two-person interaction equally often
//   N = 3..6  25 %  split evenly over N, every group activity equally often
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include "umf/generator/corpus/clips.h"

namespace umf::corpus {

inline constexpr int kMinCorpusPeople = 1;
inline constexpr int kMaxCorpusPeople = 6;

// The id of clip `index`: "umf_" and the index with at least 6 digits ("umf_000042").
std::string corpus_clip_id(int64_t index);

// The number of people of clip `index` (drawn from the mix above with the clip's own seed).
// Throws Error when 1 <= min_people <= max_people <= 6 does not hold.
int corpus_clip_people(uint64_t seed, int64_t index, int min_people, int max_people);

// Clip `index` of the corpus (seed, people range): its kind and content drawn from
// clip_seed(seed, index). clip.scene.source["generator"] names the kind.
GeneratedClip corpus_generate_clip(uint64_t seed, int64_t index, int min_people = 1,
                                   int max_people = 6);

struct CorpusBuildOptions {
  std::filesystem::path out;  // must not exist, or be an empty folder
  int64_t clips = 0;          // >= 1
  uint64_t seed = 1;
  int min_people = kMinCorpusPeople;
  int max_people = kMaxCorpusPeople;
  int threads = 0;            // 0: std::thread::hardware_concurrency()
  // Called from the building threads (serialised) after each finished clip, with the number done.
  std::function<void(int64_t done, int64_t total)> progress;
};

struct CorpusBuildReport {
  int64_t clips = 0;
  int64_t frames = 0;             // over all persons
  double motion_seconds = 0.0;    // summed clip durations
  std::map<std::string, int64_t> clips_per_split;
  double wall_seconds = 0.0;
};

// Builds the corpus into a temporary sibling folder and renames it to options.out when every
// clip is written, so a failed or interrupted build leaves nothing at options.out. Throws Error
// on bad options or when options.out holds anything.
CorpusBuildReport corpus_build(const CorpusBuildOptions& options);

}  // namespace umf::corpus
