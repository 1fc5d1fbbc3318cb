// Writing, extending and summarising a dataset in the umf corpus layout (dataset.h):
//   ROOT/motions/<id>.npz   scene file; its meta.json key "actions" lists, per person, the
//                           actions and parameters that made the clip (absent for real clips)
//   ROOT/texts/<id>.txt     captions in the HumanML3D line format "caption#tokens#0.0#0.0"
//                           (tokens without POS tags)
//   ROOT/{train,val,test}.txt  ids, one per line
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "umf/generator/text/vocab.h"
#include "umf/motion/motion.h"

namespace umf::data {

inline constexpr const char* kSplitNames[3] = {"train", "val", "test"};

// One caption as a HumanML3D texts line (whole clip: start = end = 0).
std::string caption_line(const std::string& caption);

// Writes motions/<id>.npz and texts/<id>.txt (atomically each); scene.texts are the captions.
// `actions`: per person, an array of {"name": ..., "params": {...}}; null for real clips.
void corpus_write_clip(const std::filesystem::path& root, const std::string& id,
                       const Scene& scene, const nlohmann::json& actions);

// The split of an id for a seed: train / val / test with probabilities 0.80 / 0.05 / 0.15, from a
// hash of (seed, id), so a clip keeps its split however many clips are built.
std::string split_for(const std::string& id, uint64_t seed);

// Appends ids to ROOT/<split>.txt (created when missing), atomically.
void corpus_append_split(const std::filesystem::path& root, const std::string& split,
                         const std::vector<std::string>& ids);

// Adds real clips (scene files, e.g. from `umf import`, with their captions in scene.texts) to a
// corpus folder (created when missing) under their file stems, into `split`. Every file is read
// and checked, and no id may exist already, before anything is written. Returns the ids.
std::vector<std::string> corpus_add(const std::filesystem::path& root,
                                    const std::vector<std::filesystem::path>& scenes,
                                    const std::string& split);

struct CorpusStats {
  int64_t clips = 0;
  std::map<std::string, int64_t> clips_per_split;
  std::map<int, int64_t> clips_per_people;         // N -> clips
  std::map<std::string, int64_t> clips_per_action;  // action name (or "real:<source kind>")
  // multi-person clips per kind: "interaction:<name>" (source "interaction") and
  // "group:<name>" (source "activity")
  std::map<std::string, int64_t> clips_per_activity;
  double min_duration_s = 0, mean_duration_s = 0, max_duration_s = 0, total_duration_s = 0;
  int64_t captions = 0;
  std::map<std::string, int64_t> caption_words;     // token -> occurrences
  std::vector<std::string> missing_words;           // tokens the vocabulary lacks, sorted
};

// Reads every clip listed in the splits; vocab may be null (no missing-word check).
CorpusStats corpus_stats(const std::filesystem::path& root, const text::Vocab* vocab);

}  // namespace umf::data
