// Dataset readers and training samples (see dataset.h).
#include "umf/generator/data/dataset.h"

#include <algorithm>
#include <cctype>
#include <numeric>
#include <optional>
#include <sstream>

#include "umf/motion/error.h"
#include "umf/motion/importers.h"
#include "umf/motion/io.h"
#include "umf/motion/scene_io.h"

namespace umf::data {
namespace fs = std::filesystem;

namespace {

fs::path motion_path(const DatasetIndex& index, const std::string& id) {
  switch (index.kind) {
    case DatasetKind::kCorpus: return index.root / "motions" / (id + ".npz");
    case DatasetKind::kHumanMl3d: return index.root / "new_joints" / (id + ".npy");
    case DatasetKind::kInterHuman:
      return index.root / "motions_processed" / "person1" / (id + ".npy");
  }
  return {};
}

std::optional<fs::path> existing(const fs::path& path) {
  if (fs::exists(path)) return path;
  return std::nullopt;
}

std::vector<std::string> read_ids(const fs::path& path) {
  std::vector<std::string> ids;
  std::istringstream lines(read_file_text(path));
  for (std::string line; std::getline(lines, line);) {
    const size_t b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos) continue;
    const size_t e = line.find_last_not_of(" \t\r");
    ids.push_back(line.substr(b, e - b + 1));
  }
  return ids;
}

// Fisher-Yates with the sample's rng.
std::vector<int> random_order(int n, nn::Rng& rng) {
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  for (int i = n - 1; i > 0; --i) std::swap(order[i], order[rng.below(uint64_t(i) + 1)]);
  return order;
}

// The mirrored spelling of a lower-case word, or "" when it has none.
std::string mirrored_word(const std::string& lower) {
  static const std::pair<const char*, const char*> kSwaps[] = {
      {"left", "right"},           {"right", "left"},
      {"leftward", "rightward"},   {"rightward", "leftward"},
      {"leftwards", "rightwards"}, {"rightwards", "leftwards"},
      {"clockwise", "counterclockwise"}, {"counterclockwise", "clockwise"},
      {"anticlockwise", "clockwise"},
  };
  for (const auto& [from, to] : kSwaps)
    if (lower == from) return to;
  return "";
}

// Applies the case pattern of `like` (all caps, capitalised, lower) to `word`.
std::string with_case_of(std::string word, const std::string& like) {
  const bool all_upper = std::all_of(like.begin(), like.end(), [](unsigned char c) { return std::isupper(c); });
  if (all_upper && like.size() > 1) {
    for (char& c : word) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  } else if (std::isupper(static_cast<unsigned char>(like[0]))) {
    word[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(word[0])));
  }
  return word;
}

}  // namespace

const char* dataset_kind_name(DatasetKind kind) {
  switch (kind) {
    case DatasetKind::kCorpus: return "umf-corpus";
    case DatasetKind::kHumanMl3d: return "humanml3d";
    case DatasetKind::kInterHuman: return "interhuman";
  }
  return "?";
}

DatasetKind detect_dataset(const fs::path& root) {
  if (!fs::is_directory(root)) fail(root.string(), "dataset folder not found");
  if (fs::is_directory(root / "motions") && fs::is_directory(root / "texts"))
    return DatasetKind::kCorpus;
  if (fs::is_directory(root / "new_joints")) return DatasetKind::kHumanMl3d;
  if (fs::is_directory(root / "motions_processed" / "person1")) return DatasetKind::kInterHuman;
  fail(root.string(),
       "not a dataset: expected motions/ + texts/ (umf corpus), new_joints/ (HumanML3D) or "
       "motions_processed/person1/ (InterHuman)");
}

DatasetIndex dataset_open(const fs::path& root, const std::string& split) {
  DatasetIndex index;
  index.root = root;
  index.kind = detect_dataset(root);
  index.split = split;
  fs::path split_file = root / (split + ".txt");
  if (!fs::exists(split_file) && fs::exists(root / "split" / (split + ".txt")))
    split_file = root / "split" / (split + ".txt");
  if (!fs::exists(split_file)) fail(root.string(), "no split file " + split + ".txt");
  index.ids = read_ids(split_file);
  for (const std::string& id : index.ids)
    if (!fs::exists(motion_path(index, id)))
      fail(split_file.string(), "clip '" + id + "' has no motion file " +
                                    motion_path(index, id).string());
  return index;
}

Scene dataset_clip(const DatasetIndex& index, size_t i) {
  const std::string& id = index.ids.at(i);
  switch (index.kind) {
    case DatasetKind::kCorpus: {
      Scene scene = scene_read(motion_path(index, id));
      if (const auto texts = existing(index.root / "texts" / (id + ".txt"))) {
        scene.texts.clear();
        for (const Caption& c : humanml3d_parse_captions(read_file_text(*texts), texts->string()))
          scene.texts.push_back(c.text);
      }
      return scene;
    }
    case DatasetKind::kHumanMl3d:
      return import_humanml3d(motion_path(index, id), existing(index.root / "texts" / (id + ".txt")));
    case DatasetKind::kInterHuman: {
      std::vector<fs::path> persons = {motion_path(index, id)};
      const fs::path second = index.root / "motions_processed" / "person2" / (id + ".npy");
      if (fs::exists(second)) persons.push_back(second);
      return import_interhuman(persons, existing(index.root / "annots" / (id + ".txt")));
    }
  }
  return {};
}

std::string mirror_caption(const std::string& caption) {
  std::string out;
  size_t i = 0;
  while (i < caption.size()) {
    if (!std::isalpha(static_cast<unsigned char>(caption[i]))) {
      out += caption[i++];
      continue;
    }
    size_t j = i;
    while (j < caption.size() && std::isalpha(static_cast<unsigned char>(caption[j]))) ++j;
    const std::string word = caption.substr(i, j - i);
    std::string lower = word;
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const std::string swapped = mirrored_word(lower);
    out += swapped.empty() ? word : with_case_of(swapped, word);
    i = j;
  }
  return out;
}

Scene scene_mirror(const Scene& scene) {
  Scene out = scene;
  for (Motion& m : out.people) m = motion_mirror(m);
  for (std::string& text : out.texts) text = mirror_caption(text);
  return out;
}

TrainingSample dataset_sample(const DatasetIndex& index, size_t i, const SampleOptions& options,
                              nn::Rng& rng) {
  Scene scene = dataset_clip(index, i);
  for (Motion& m : scene.people) m = motion_resample(m, options.fps);
  const int64_t T = scene.num_frames();
  if (T < 2) fail(index.ids[i], "clip has fewer than 2 frames at " + std::to_string(options.fps) + " fps");
  // features have T - 1 rows: keep at most max_frames of them
  const int64_t keep = std::min<int64_t>(T, options.max_frames + 1);
  const int64_t start = options.random_crop ? int64_t(rng.below(uint64_t(T - keep) + 1)) : 0;
  if (keep < T)
    for (Motion& m : scene.people) m = motion_crop(m, start, keep);

  TrainingSample sample;
  sample.id = index.ids[i];
  sample.interaction = scene.num_people() > 1;
  sample.mirrored = options.mirror && rng.below(2) == 1;
  if (sample.mirrored) scene = scene_mirror(scene);
  if (options.shuffle_persons) {
    sample.person_order = random_order(scene.num_people(), rng);
  } else {
    sample.person_order.resize(scene.num_people());
    std::iota(sample.person_order.begin(), sample.person_order.end(), 0);
  }
  Scene ordered = scene;
  for (int k = 0; k < scene.num_people(); ++k) ordered.people[k] = scene.people[sample.person_order[k]];
  sample.persons = scene_features(ordered);
  if (!scene.texts.empty()) sample.text = scene.texts[rng.below(scene.texts.size())];
  return sample;
}

}  // namespace umf::data
