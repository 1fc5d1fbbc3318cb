// umf: text in, physically checked multi-person motion out. This file only wires subcommands.
#include <CLI/CLI.hpp>
#include <iostream>

#include "commands.h"
#include "umf/motion/error.h"

int main(int argc, char** argv) {
  CLI::App app{"umf: text-to-motion for many people, physically checked and streamed", "umf"};
  app.set_version_flag("--version", std::string("umf ") + UMF_VERSION);
  app.require_subcommand(1);
  umf::cli::Registry registry(app);
  umf::cli::register_all(registry);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return umf::cli::kExitUsage;
  }
  try {
    return registry.run_selected();
  } catch (const umf::Error& e) {
    std::cerr << "umf: error: " << e.what() << "\n";
    return umf::cli::kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "umf: error: " << e.what() << "\n";
    return umf::cli::kExitFailure;
  }
}
