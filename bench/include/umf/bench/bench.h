// Benchmarks run by `umf bench NAME`. Each writes progress to `log` and returns one JSON object
// of figures (the CLI prints it as its last line).
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

namespace umf::bench {

struct BenchOptions {
  int repeats = 5;        // timed repetitions (the median is reported)
  std::string data_dir;   // optional input folder (benchmarks that need real data)
};

struct Benchmark {
  std::string name;
  std::string description;
  std::function<nlohmann::json(const BenchOptions&, std::ostream& log)> run;
};

// Every registered benchmark, in a fixed order.
const std::vector<Benchmark>& benchmarks();

}  // namespace umf::bench
