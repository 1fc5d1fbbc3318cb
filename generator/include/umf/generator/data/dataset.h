// Training datasets: one reader for our corpus layout and for real HumanML3D and InterHuman
// trees, giving clips (scenes with captions) and training samples (262-dim features).
//
// Layouts, detected from the folder:
//   umf corpus   ROOT/motions/<id>.npz (scene files), ROOT/texts/<id>.txt (HumanML3D caption
//                lines), ROOT/{train,val,test}.txt (ids, one per line)
//   HumanML3D    ROOT/new_joints/<id>.npy ((T, 22, 3), 20 fps, Y-up), ROOT/texts/<id>.txt,
//                ROOT/{train,val,test}.txt
//   InterHuman   ROOT/motions_processed/person1/<id>.npy and person2/<id>.npy ((T, 492), 30 fps),
//                ROOT/annots/<id>.txt (one caption per line), ROOT/{train,val,test}.txt
// (InterHuman's split files may also sit in ROOT/split/.) Every reader goes through the importers
// of umf::motion, so a clip is always a Scene in the world frame W.
//
// A training sample is one clip at the model's frame rate (resampled), optionally mirrored
// (left/right joints swapped and reflected, and the words "left"/"right", "clockwise" /
// "counterclockwise" swapped in the caption), with its persons in a random order for
// interactions, as 262-dim InterGen features all in the first person's canonical frame.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "umf/generator/nn/rng.h"
#include "umf/motion/features.h"
#include "umf/motion/motion.h"

namespace umf::data {

enum class DatasetKind { kCorpus, kHumanMl3d, kInterHuman };

const char* dataset_kind_name(DatasetKind kind);  // "umf-corpus", "humanml3d", "interhuman"

// Which layout a folder holds; throws Error naming the folder when it is none of them.
DatasetKind detect_dataset(const std::filesystem::path& root);

struct DatasetIndex {
  std::filesystem::path root;
  DatasetKind kind = DatasetKind::kCorpus;
  std::string split;             // "train", "val", "test"
  std::vector<std::string> ids;  // in the split file's order
};

// Reads ROOT/<split>.txt (or ROOT/split/<split>.txt); ids that have no motion file are an error.
DatasetIndex dataset_open(const std::filesystem::path& root, const std::string& split);

// One clip of a dataset as a scene with its captions (in scene.texts).
Scene dataset_clip(const DatasetIndex& index, size_t i);

struct SampleOptions {
  double fps = 30.0;          // the model's frame rate
  int64_t max_frames = 300;   // longer clips are cropped (at a random start when random_crop)
  bool random_crop = true;
  bool mirror = true;         // mirror with probability 1/2
  bool shuffle_persons = true;  // random person order for multi-person clips
};

struct TrainingSample {
  std::string id;
  std::vector<FeatureMatrix> persons;  // (F, 262) each, person 0's canonical frame
  std::string text;                    // one caption drawn at random ("" when the clip has none)
  bool interaction = false;            // from a multi-person clip (P-Flow's dataset token)
  bool mirrored = false;
  std::vector<int> person_order;       // which scene person each entry is
};

// The sample for clip i; all randomness (crop, mirror, order, caption) from rng.
TrainingSample dataset_sample(const DatasetIndex& index, size_t i, const SampleOptions& options,
                              nn::Rng& rng);

// The caption with left/right (and clockwise/counterclockwise) swapped, word by word, keeping
// case and punctuation: "Raises the Left hand." -> "Raises the Right hand.".
std::string mirror_caption(const std::string& caption);

// The scene with every person mirrored (motion_mirror) and its captions mirrored.
Scene scene_mirror(const Scene& scene);

}  // namespace umf::data
