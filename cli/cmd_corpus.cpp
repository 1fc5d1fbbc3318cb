// `umf corpus add|stats`: the training-data folder (layout in generator/data/corpus_io.h).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <regex>

#include "cli_util.h"
#include "commands.h"
#include "umf/generator/corpus/build.h"
#include "umf/generator/corpus/validity.h"
#include "umf/generator/data/corpus_io.h"
#include "umf/motion/error.h"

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
          {"clips_per_people",
           [&s] {
             nlohmann::json j = nlohmann::json::object();
             for (const auto& [n, count] : s.clips_per_people) j[std::to_string(n)] = count;
             return j;
           }()},
          {"clips_per_action", s.clips_per_action},
          {"clips_per_activity", s.clips_per_activity},
          {"duration_s",
           {{"min", s.min_duration_s},
            {"mean", s.mean_duration_s},
            {"max", s.max_duration_s},
            {"total", s.total_duration_s}}},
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
  for (const auto& [activity, count] : s.clips_per_activity)
    std::printf("  %-31s %lld clips\n", activity.c_str(), static_cast<long long>(count));
  std::printf("  duration  min %.2f s, mean %.2f s, max %.2f s\n", s.min_duration_s,
              s.mean_duration_s, s.max_duration_s);
  std::printf("  captions  %lld, vocabulary %zu words, %zu missing from the word vectors\n",
              static_cast<long long>(s.captions), s.caption_words.size(), s.missing_words.size());
  for (const std::string& w : s.missing_words) std::printf("  missing   %s\n", w.c_str());
}

struct BuildCliOptions {
  std::string out;
  int64_t clips = 0;
  uint64_t seed = 1;
  std::string people = "1-6";
  int threads = 0;
  bool quiet = false;
};

// "3" or "1-6" -> {low, high}; throws Error naming the option otherwise.
std::pair<int, int> parse_people(const std::string& text) {
  std::smatch m;
  if (std::regex_match(text, m, std::regex(R"((\d)(?:-(\d))?)"))) {
    const int low = std::stoi(m[1]);
    const int high = m[2].matched ? std::stoi(m[2]) : low;
    if (low >= corpus::kMinCorpusPeople && high <= corpus::kMaxCorpusPeople && low <= high)
      return {low, high};
  }
  throw Error("--people '" + text + "': expected N or LOW-HIGH within 1-6, e.g. 2 or 1-6");
}

}  // namespace

void register_corpus(Registry& registry) {
  CLI::App* group = registry.add_group(registry.app(), "corpus", "Training-data folders");

  auto build = std::make_shared<BuildCliOptions>();
  CLI::App* build_cmd = registry.add(
      *group, "build", "Generate a captioned procedural corpus of 1 to 6 people", [build] {
        corpus::CorpusBuildOptions options;
        options.out = build->out;
        options.clips = build->clips;
        options.seed = build->seed;
        std::tie(options.min_people, options.max_people) = parse_people(build->people);
        options.threads = build->threads;
        auto bar = std::make_shared<ProgressBar>("clips", 10, build->quiet);
        options.progress = [bar](int64_t done, int64_t total) { bar->update(done, total); };
        const corpus::CorpusBuildReport report = corpus::corpus_build(options);
        std::printf(
            "wrote %lld clips (%.1f min of motion) to %s in %.1f s: train %lld, val %lld, test "
            "%lld\n",
            static_cast<long long>(report.clips), report.motion_seconds / 60.0, build->out.c_str(),
            report.wall_seconds, static_cast<long long>(report.clips_per_split.at("train")),
            static_cast<long long>(report.clips_per_split.at("val")),
            static_cast<long long>(report.clips_per_split.at("test")));
        return kExitOk;
      });
  build_cmd->add_option("--out", build->out, "Corpus folder to create (new or empty)")->required();
  build_cmd->add_option("--clips", build->clips, "Number of clips")
      ->required()
      ->check(CLI::Range(int64_t{1}, int64_t{10'000'000}));
  build_cmd->add_option("--seed", build->seed, "Seed: the same seed gives byte-identical files")
      ->default_val(1);
  build_cmd
      ->add_option("--people", build->people, "Number of people per clip, N or LOW-HIGH within 1-6")
      ->default_val("1-6");
  build_cmd->add_option("--threads", build->threads, "Worker threads (0: one per core)")
      ->default_val(0)
      ->check(CLI::Range(0, 256));
  build_cmd->add_flag("--quiet", build->quiet, "No progress bar");

  auto check = std::make_shared<CorpusCliOptions>();
  CLI::App* check_cmd = registry.add(
      *group, "check", "Check every procedural clip against the corpus validity criteria", [check] {
        auto bar = std::make_shared<ProgressBar>("clips", 10, check->json);
        const corpus::CorpusCheck c = corpus::corpus_check(
            check->dir, {}, 0, [bar](int64_t done, int64_t total) { bar->update(done, total); });
        const corpus::ClipValidity& w = c.worst;
        if (check->json) {
          std::cout << nlohmann::json{{"clips", c.clips},
                                      {"real_clips", c.real_clips},
                                      {"invalid_clips", c.invalid_clips},
                                      {"skating_ratio", c.skating_ratio},
                                      {"worst",
                                       {{"bone_range_m", w.bone_range_m},
                                        {"min_z_m", w.min_z_m},
                                        {"planted_slide_mean_mm", w.planted_slide_mean_mm},
                                        {"skating_ratio", w.skating_ratio},
                                        {"jitter_mean_m_per_s3", w.jitter_mean_m_per_s3},
                                        {"joint_speed_m_per_s", w.max_joint_speed_m_per_s},
                                        {"limb_bend_deg", w.max_limb_bend_deg},
                                        {"min_clearance_m",
                                         c.clips > 0 && std::isfinite(w.min_clearance_m)
                                             ? nlohmann::json(w.min_clearance_m)
                                             : nlohmann::json()}}},
                                      {"problems", c.problems}}
                           .dump()
                    << "\n";
        } else {
          std::printf(
              "%s: %lld procedural clips checked (%lld real clips not checked), %lld invalid\n",
              check->dir.c_str(), static_cast<long long>(c.clips),
              static_cast<long long>(c.real_clips), static_cast<long long>(c.invalid_clips));
          std::printf("  corpus foot-skating ratio %.4f (limit 0.10)\n", c.skating_ratio);
          std::printf(
              "  worst clip: bone range %.2g m, lowest joint %.4f m, planted slide %.2f mm/frame, "
              "skating %.4f,\n              mean jerk %.0f m/s^3, joint speed %.1f m/s, "
              "knee/elbow bend %.0f deg, clearance %.3f m\n",
              w.bone_range_m, w.min_z_m, w.planted_slide_mean_mm, w.skating_ratio,
              w.jitter_mean_m_per_s3, w.max_joint_speed_m_per_s, w.max_limb_bend_deg,
              w.min_clearance_m);
          constexpr size_t kShown = 20;
          for (size_t i = 0; i < std::min(kShown, c.problems.size()); ++i)
            std::printf("  invalid %s\n", c.problems[i].c_str());
          if (c.problems.size() > kShown)
            std::printf("  ... and %zu more problem(s) (--json lists up to %zu)\n",
                        c.problems.size() - kShown, corpus::kMaxReportedProblems);
        }
        if (c.invalid_clips > 0 || c.skating_ratio > 0.10)
          throw Error(check->dir + ": " + std::to_string(c.invalid_clips) +
                      " invalid clip(s), corpus skating ratio " + std::to_string(c.skating_ratio));
        return kExitOk;
      });
  check_cmd->add_option("dir", check->dir, "Corpus folder")->required();
  check_cmd->add_flag("--json", check->json, "Print one JSON object (and no progress)");

  auto add = std::make_shared<CorpusCliOptions>();
  CLI::App* add_cmd = registry.add(
      *group, "add", "Add real clips (scene files with captions) to a corpus folder", [add] {
        std::vector<std::filesystem::path> files(add->from.begin(), add->from.end());
        const auto ids = data::corpus_add(add->dir, files, add->split);
        std::printf("added %zu clip(s) to %s (split %s)\n", ids.size(), add->dir.c_str(),
                    add->split.c_str());
        return kExitOk;
      });
  add_cmd->add_option("dir", add->dir, "Corpus folder (created when missing)")->required();
  add_cmd->add_option("--from", add->from, "Scene files (.npz) with captions, e.g. from umf import")
      ->required();
  add_cmd->add_option("--split", add->split, "Split to add them to")
      ->default_val("train")
      ->check(CLI::IsMember({"train", "val", "test"}));

  auto stats = std::make_shared<CorpusCliOptions>();
  CLI::App* stats_cmd =
      registry.add(*group, "stats",
                   "Counts per action and per number of people, durations, caption words", [stats] {
                     const text::Vocab vocab = text::Vocab::load(vocab_path(stats->vocab));
                     const data::CorpusStats s = data::corpus_stats(stats->dir, &vocab);
                     if (stats->json)
                       std::cout << stats_json(s).dump() << "\n";
                     else
                       print_stats(stats->dir, s);
                     return kExitOk;
                   });
  stats_cmd->add_option("dir", stats->dir, "Corpus folder")->required();
  stats_cmd->add_option("--vocab", stats->vocab,
                        "Vocabulary for the missing-word check (default: bundled)");
  stats_cmd->add_flag("--json", stats->json, "Print one JSON object");
}

}  // namespace umf::cli
