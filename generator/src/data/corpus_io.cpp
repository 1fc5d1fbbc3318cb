// Writing, extending and summarising a corpus folder (see corpus_io.h).
#include "umf/generator/data/corpus_io.h"

#include <algorithm>
#include <set>

#include "umf/generator/data/dataset.h"
#include "umf/generator/text/tokenizer.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"
#include "umf/motion/scene_io.h"

namespace umf::data {
namespace fs = std::filesystem;

namespace {

// FNV-1a over the seed's bytes and the id: stable across platforms and runs.
uint64_t hash_id(const std::string& id, uint64_t seed) {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&h](unsigned char byte) {
    h ^= byte;
    h *= 1099511628211ull;
  };
  for (int i = 0; i < 8; ++i) mix(static_cast<unsigned char>(seed >> (8 * i)));
  for (char c : id) mix(static_cast<unsigned char>(c));
  return h;
}

void check_split_name(const std::string& split) {
  for (const char* name : kSplitNames)
    if (split == name) return;
  throw Error("split '" + split + "' is not one of train, val, test");
}

std::vector<std::string> read_lines(const fs::path& path) {
  std::vector<std::string> lines;
  if (!fs::exists(path)) return lines;
  const std::string text = read_file_text(path);
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty()) lines.push_back(line);
    start = end + 1;
  }
  return lines;
}

}  // namespace

std::string caption_line(const std::string& caption) {
  std::string tokens;
  for (const std::string& t : text::tokenize(caption)) tokens += (tokens.empty() ? "" : " ") + t;
  return caption + "#" + tokens + "#0.0#0.0";
}

void corpus_write_clip(const fs::path& root, const std::string& id, const Scene& scene,
                       const nlohmann::json& actions) {
  Scene out = scene;
  if (!actions.is_null()) out.extra_meta["actions"] = actions;
  fs::create_directories(root / "motions");
  fs::create_directories(root / "texts");
  scene_write(root / "motions" / (id + ".npz"), out);
  std::string lines;
  for (const std::string& caption : scene.texts) lines += caption_line(caption) + "\n";
  write_file_atomic(root / "texts" / (id + ".txt"), lines);
}

std::string split_for(const std::string& id, uint64_t seed) {
  const uint64_t bucket = hash_id(id, seed) % 100;  // 0..99
  if (bucket < 80) return "train";
  if (bucket < 85) return "val";
  return "test";
}

void corpus_append_split(const fs::path& root, const std::string& split,
                         const std::vector<std::string>& ids) {
  check_split_name(split);
  const fs::path path = root / (split + ".txt");
  std::string text;
  for (const std::string& line : read_lines(path)) text += line + "\n";
  for (const std::string& id : ids) text += id + "\n";
  write_file_atomic(path, text);
}

std::vector<std::string> corpus_add(const fs::path& root, const std::vector<fs::path>& scenes,
                                    const std::string& split) {
  check_split_name(split);
  if (scenes.empty()) throw Error("corpus add: no scene files given");
  // read and check everything first: a bad file or a clash writes nothing
  std::vector<std::string> ids;
  std::vector<Scene> loaded;
  std::set<std::string> seen;
  for (const fs::path& path : scenes) {
    const std::string id = path.stem().string();
    if (!seen.insert(id).second) fail(path.string(), "id '" + id + "' is given twice");
    if (fs::exists(root / "motions" / (id + ".npz")))
      fail(path.string(), "the corpus already has a clip '" + id + "'");
    loaded.push_back(scene_read(path));
    if (loaded.back().texts.empty())
      fail(path.string(), "the scene has no captions (import it with its texts)");
    ids.push_back(id);
  }
  for (size_t i = 0; i < ids.size(); ++i)
    corpus_write_clip(root, ids[i], loaded[i], nlohmann::json());
  corpus_append_split(root, split, ids);
  return ids;
}

CorpusStats corpus_stats(const fs::path& root, const text::Vocab* vocab) {
  if (detect_dataset(root) != DatasetKind::kCorpus)
    fail(root.string(), "not a umf corpus folder (motions/ and texts/)");
  CorpusStats stats;
  std::set<std::string> done;
  for (const char* split : kSplitNames) {
    if (!fs::exists(root / (std::string(split) + ".txt"))) continue;
    const DatasetIndex index = dataset_open(root, split);
    stats.clips_per_split[split] = static_cast<int64_t>(index.ids.size());
    for (size_t i = 0; i < index.ids.size(); ++i) {
      if (!done.insert(index.ids[i]).second) continue;
      const Scene scene = dataset_clip(index, i);
      ++stats.clips;
      ++stats.clips_per_people[scene.num_people()];
      const double duration = scene.people.front().duration_s();
      stats.min_duration_s = stats.clips == 1 ? duration : std::min(stats.min_duration_s, duration);
      stats.max_duration_s = std::max(stats.max_duration_s, duration);
      stats.total_duration_s += duration;
      // actions: every distinct action name of the clip counts once
      std::set<std::string> names;
      const auto actions = scene.extra_meta.find("actions");
      if (actions != scene.extra_meta.end() && actions->is_array()) {
        for (const auto& person : *actions)
          if (person.is_array())
            for (const auto& action : person)
              if (action.is_object()) names.insert(action.value("name", std::string("?")));
      } else {
        names.insert("real:" + scene.source.value("kind", std::string("unknown")));
      }
      for (const std::string& name : names) ++stats.clips_per_action[name];
      if (scene.source.contains("interaction") && scene.source["interaction"].is_string())
        ++stats.clips_per_activity["interaction:" + scene.source["interaction"].get<std::string>()];
      if (scene.source.contains("activity") && scene.source["activity"].is_string())
        ++stats.clips_per_activity["group:" + scene.source["activity"].get<std::string>()];
      for (const std::string& caption : scene.texts) {
        ++stats.captions;
        for (const std::string& token : text::tokenize(caption)) ++stats.caption_words[token];
      }
    }
  }
  if (stats.clips > 0) stats.mean_duration_s = stats.total_duration_s / double(stats.clips);
  if (vocab)
    for (const auto& [word, count] : stats.caption_words)
      if (vocab->encode(word).unknown.size() > 0) stats.missing_words.push_back(word);
  return stats;
}

}  // namespace umf::data
