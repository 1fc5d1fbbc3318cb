// Building a whole procedural corpus (see build.h).
#include "umf/generator/corpus/build.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <mutex>

#include "parallel.h"
#include "umf/generator/corpus/groups.h"
#include "umf/generator/corpus/interactions.h"
#include "umf/generator/data/corpus_io.h"
#include "umf/motion/error.h"

namespace umf::corpus {
namespace fs = std::filesystem;

namespace {

// The share of each number of people in a full 1..6 corpus (see build.h).
double people_weight(int n) { return n == 1 ? 0.40 : n == 2 ? 0.35 : 0.25 / 4.0; }

void check_people_range(int min_people, int max_people) {
  if (min_people < kMinCorpusPeople || max_people > kMaxCorpusPeople || min_people > max_people)
    throw Error("corpus: people range " + std::to_string(min_people) + "-" +
                std::to_string(max_people) + " is not within 1-6 (low <= high)");
}

// Draws the number of people with the clip's own stream, before anything else of the clip.
int draw_people(nn::Rng& rng, int min_people, int max_people) {
  double total = 0.0;
  for (int n = min_people; n <= max_people; ++n) total += people_weight(n);
  double u = rng.uniform() * total;
  for (int n = min_people; n < max_people; ++n) {
    u -= people_weight(n);
    if (u < 0.0) return n;
  }
  return max_people;
}

GeneratedClip generate_single(nn::Rng& rng) {
  // locomotion 45 %, in-place actions 35 %, sequences of locomotion and actions 20 %
  const float u = rng.uniform();
  if (u < 0.45f) return generate_locomotion_clip(rng);
  if (u < 0.80f) return generate_action_clip(rng);
  return generate_sequence_clip(rng);
}

GeneratedClip generate_for(nn::Rng& rng, int people) {
  if (people == 1) return generate_single(rng);
  if (people == 2) return generate_interaction_clip(rng);
  return generate_group_clip(rng, people);
}

// A hidden folder next to `out` ("out" -> ".out.partial-<pid>") to build into.
fs::path temp_sibling(const fs::path& out) {
  fs::path absolute = fs::absolute(out).lexically_normal();
  if (absolute.filename().empty()) absolute = absolute.parent_path();  // "dir/" -> "dir"
  std::string name = ".";
  name.append(absolute.filename().string());
  name.append(".partial-");
  name.append(std::to_string(::getpid()));
  return absolute.parent_path() / name;
}

void check_out_folder(const fs::path& out) {
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec)) throw Error(out.string() + ": exists and is not a folder");
  if (!fs::is_empty(out, ec))
    throw Error(out.string() + ": the folder is not empty (give a new or empty folder)");
}

}  // namespace

std::string corpus_clip_id(int64_t index) {
  if (index < 0) throw Error("corpus: negative clip index");
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "umf_%06lld", static_cast<long long>(index));
  return buffer;
}

int corpus_clip_people(uint64_t seed, int64_t index, int min_people, int max_people) {
  check_people_range(min_people, max_people);
  nn::Rng rng(clip_seed(seed, index));
  return draw_people(rng, min_people, max_people);
}

GeneratedClip corpus_generate_clip(uint64_t seed, int64_t index, int min_people, int max_people) {
  check_people_range(min_people, max_people);
  nn::Rng rng(clip_seed(seed, index));
  const int people = draw_people(rng, min_people, max_people);
  return generate_for(rng, people);
}

CorpusBuildReport corpus_build(const CorpusBuildOptions& options) {
  if (options.clips < 1) throw Error("corpus build: --clips must be at least 1");
  if (options.clips > 10'000'000) throw Error("corpus build: --clips is above 10,000,000");
  check_people_range(options.min_people, options.max_people);
  if (options.out.empty()) throw Error("corpus build: no output folder");
  check_out_folder(options.out);
  const auto start = std::chrono::steady_clock::now();
  const fs::path temp = temp_sibling(options.out);
  fs::create_directories(fs::path(temp).parent_path());
  fs::remove_all(temp);
  fs::create_directories(temp / "motions");
  fs::create_directories(temp / "texts");

  std::mutex mutex;  // guards the fields below and the progress callback
  int64_t done = 0, frames = 0;
  double motion_seconds = 0.0;
  try {
    parallel_for(options.clips, options.threads, [&](int64_t i) {
      const GeneratedClip clip =
          corpus_generate_clip(options.seed, i, options.min_people, options.max_people);
      data::corpus_write_clip(temp, corpus_clip_id(i), clip.scene, clip.actions);
      std::lock_guard<std::mutex> lock(mutex);
      ++done;
      frames += clip.scene.num_people() * clip.scene.people.front().num_frames();
      motion_seconds += clip.scene.people.front().duration_s();
      if (options.progress) options.progress(done, options.clips);
    });
  } catch (...) {
    fs::remove_all(temp);
    throw;
  }

  CorpusBuildReport report;
  std::map<std::string, std::vector<std::string>> splits;
  for (const char* split : data::kSplitNames) splits[split];
  for (int64_t i = 0; i < options.clips; ++i) {
    const std::string id = corpus_clip_id(i);
    splits[data::split_for(id, options.seed)].push_back(id);
  }
  for (const auto& [split, ids] : splits) {
    data::corpus_append_split(temp, split, ids);
    report.clips_per_split[split] = static_cast<int64_t>(ids.size());
  }
  std::error_code ec;
  if (fs::exists(options.out, ec)) fs::remove(options.out);  // empty (checked above)
  fs::rename(temp, options.out);

  report.clips = done;
  report.frames = frames;
  report.motion_seconds = motion_seconds;
  report.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace umf::corpus
