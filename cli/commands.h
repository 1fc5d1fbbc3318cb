// Subcommand registry of the `umf` CLI. Each cmd_*.cpp file adds its subcommands here; main()
// parses the arguments and runs the one selected. Commands return an exit code; bad input is
// thrown as umf::Error and becomes exit code 1 with a one-line message.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace umf::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // bad data or a failed run
inline constexpr int kExitUsage = 2;    // bad command line

class Registry {
 public:
  explicit Registry(CLI::App& app) : app_(app) {}

  CLI::App& app() { return app_; }

  // Adds subcommand `name` under `parent`; `run` is called when it is the one selected.
  CLI::App* add(CLI::App& parent, const std::string& name, const std::string& description,
                std::function<int()> run);

  // Adds a group of subcommands (e.g. `import`) that itself needs one of its subcommands.
  CLI::App* add_group(CLI::App& parent, const std::string& name, const std::string& description);

  // Runs the selected command after parsing.
  int run_selected() const;

 private:
  CLI::App& app_;
  std::vector<std::pair<CLI::App*, std::function<int()>>> commands_;
};

void register_all(Registry& registry);

// One registration function per command file.
void register_help(Registry& registry);
void register_info(Registry& registry);
void register_import(Registry& registry);
void register_export(Registry& registry);
void register_bench(Registry& registry);
void register_corpus(Registry& registry);
void register_vocab(Registry& registry);
void register_humanoid(Registry& registry);
void register_retarget(Registry& registry);
void register_render(Registry& registry);
void register_score(Registry& registry);
void register_serve(Registry& registry);
void register_subscribe(Registry& registry);
void register_vae(Registry& registry);
void register_flow(Registry& registry);  // after register_vae (it adds to `train`)
void register_eval(Registry& registry);

}  // namespace umf::cli
