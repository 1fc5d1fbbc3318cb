// `umf corpus add|stats`: the training-data folder (layout in generator/data/corpus_io.h).
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli_util.h"
#include "commands.h"
#include "umf/generator/data/corpus_io.h"

namespace umf::cli {
namespace {

struct CorpusCliOptions {
  std::string dir;
  std::vector<std::string> from;
  std::string split = "train";
  std::string vocab;
  bool json = false;
};

nlohmann::json stats_json(const data::CorpusStats& s) {
  return {{"clips", s.clips},
          {"clips_per_split", s.clips_per_split},
          {"clips_per_people", [&s] {
             nlohmann::json j = nlohmann::json::object();
             for (const auto& [n, count] : s.clips_per_people) j[std::to_string(n)] = count;
             return j;
           }()},
          {"clips_per_action", s.clips_per_action},
          {"duration_s", {{"min", s.min_duration_s}, {"mean", s.mean_duration_s},
                          {"max", s.max_duration_s}, {"total", s.total_duration_s}}},
          {"captions", s.captions},
          {"caption_vocabulary", s.caption_words.size()},
          {"missing_words", s.missing_words}};
}

void print_stats(const std::string& dir, const data::CorpusStats& s) {
  std::printf("%s: %lld clips, %.1f min of motion\n", dir.c_str(), static_cast<long long>(s.clips),
              s.total_duration_s / 60.0);
  for (const auto& [split, count] : s.clips_per_split)
    std::printf("  split %-6s %lld\n", split.c_str(), static_cast<long long>(count));
  for (const auto& [n, count] : s.clips_per_people)
    std::printf("  people %-3d %lld clips\n", n, static_cast<long long>(count));
  for (const auto& [action, count] : s.clips_per_action)
    std::printf("  action %-24s %lld clips\n", action.c_str(), static_cast<long long>(count));
  std::printf("  duration  min %.2f s, mean %.2f s, max %.2f s\n", s.min_duration_s,
              s.mean_duration_s, s.max_duration_s);
  std::printf("  captions  %lld, vocabulary %zu words, %zu missing from the word vectors\n",
              static_cast<long long>(s.captions), s.caption_words.size(), s.missing_words.size());
  for (const std::string& w : s.missing_words) std::printf("  missing   %s\n", w.c_str());
}

}  // namespace

void register_corpus(Registry& registry) {
  CLI::App* group = registry.add_group(registry.app(), "corpus", "Training-data folders");

  auto add = std::make_shared<CorpusCliOptions>();
  CLI::App* add_cmd = registry.add(*group, "add", "Add real clips (scene files with captions) to a corpus folder", [add] {
    std::vector<std::filesystem::path> files(add->from.begin(), add->from.end());
    const auto ids = data::corpus_add(add->dir, files, add->split);
    std::printf("added %zu clip(s) to %s (split %s)\n", ids.size(), add->dir.c_str(), add->split.c_str());
    return kExitOk;
  });
  add_cmd->add_option("dir", add->dir, "Corpus folder (created when missing)")->required();
  add_cmd->add_option("--from", add->from, "Scene files (.npz) with captions, e.g. from umf import")->required();
  add_cmd->add_option("--split", add->split, "Split to add them to")
      ->default_val("train")
      ->check(CLI::IsMember({"train", "val", "test"}));

  auto stats = std::make_shared<CorpusCliOptions>();
  CLI::App* stats_cmd = registry.add(*group, "stats", "Counts per action and per number of people, durations, caption words", [stats] {
    const text::Vocab vocab =
        text::Vocab::load(stats->vocab.empty() ? bundled_model_path("vocab/wink-sg100d-30k.vocab")
                                               : std::filesystem::path(stats->vocab));
    const data::CorpusStats s = data::corpus_stats(stats->dir, &vocab);
    if (stats->json)
      std::cout << stats_json(s).dump() << "\n";
    else
      print_stats(stats->dir, s);
    return kExitOk;
  });
  stats_cmd->add_option("dir", stats->dir, "Corpus folder")->required();
  stats_cmd->add_option("--vocab", stats->vocab, "Vocabulary for the missing-word check (default: bundled)");
  stats_cmd->add_flag("--json", stats->json, "Print one JSON object");
}

}  // namespace umf::cli
