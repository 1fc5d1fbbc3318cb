// `umf bench [NAME]`: runs a benchmark; its figures are the last line, one JSON object.
#include <iostream>
#include <memory>

#include "commands.h"
#include "umf/bench/bench.h"
#include "umf/motion/error.h"

namespace umf::cli {
namespace {

struct BenchCliOptions {
  std::string name;
  int repeats = 5;
  int threads = 0;
};

int list_benchmarks() {
  std::cout << "benchmarks (umf bench NAME):\n";
  for (const auto& b : bench::benchmarks()) std::cout << "  " << b.name << "  " << b.description << "\n";
  return kExitOk;
}

}  // namespace

void register_bench(Registry& registry) {
  auto o = std::make_shared<BenchCliOptions>();
  CLI::App* cmd = registry.add(registry.app(), "bench", "Run a benchmark (no NAME: list them)", [o] {
    if (o->name.empty()) return list_benchmarks();
    for (const auto& b : bench::benchmarks()) {
      if (b.name != o->name) continue;
      bench::BenchOptions options;
      options.repeats = o->repeats;
      options.threads = o->threads;
      // the last line: one flat JSON object, the benchmark's name first
      const nlohmann::json figures = b.run(options, std::cerr);
      nlohmann::ordered_json line = {{"benchmark", b.name}};
      for (const auto& [key, value] : figures.items()) line[key] = value;
      std::cout << line.dump() << "\n";
      return kExitOk;
    }
    throw Error("bench: unknown benchmark '" + o->name + "' (umf bench lists them)");
  });
  cmd->add_option("name", o->name, "Benchmark name");
  cmd->add_option("--repeats", o->repeats, "Timed repetitions (median reported)")
      ->default_val(5)
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--threads", o->threads, "OpenMP threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
}

}  // namespace umf::cli
