// Benchmarks run by `umf bench NAME`. Each writes progress to `log` and returns one JSON object
// of figures (the CLI prints it as its last line).
#pragma once

#include <algorithm>
#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace umf::bench {

struct BenchOptions {
  int repeats = 5;        // timed repetitions (the median is reported)
  std::string data_dir;   // optional input folder (benchmarks that need real data)
  int threads = 0;        // OpenMP threads for the engine (0: all cores)
};

struct Benchmark {
  std::string name;
  std::string description;
  std::function<nlohmann::json(const BenchOptions&, std::ostream& log)> run;
};

// The median of v (not empty; the upper one of an even count).
inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Wall time of one run of fn, in seconds.
template <typename Fn>
double run_seconds(Fn&& fn) {
  const auto start = std::chrono::steady_clock::now();
  fn();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Median wall time of `repeats` (>= 1) runs of fn, in seconds.
template <typename Fn>
double median_seconds(int repeats, Fn&& fn) {
  std::vector<double> times;
  for (int i = 0; i < repeats; ++i) times.push_back(run_seconds(fn));
  return median(std::move(times));
}

// The engine benchmark (engine_bench.cpp).
const Benchmark& engine_benchmark();

// Eigen's float32 GEMM on a 512^3 product, GFLOP/s (median of 4 x repeats): the peak the
// engine's figures are a fraction of.
double gemm_peak_gflops(int repeats);

// The VAE benchmark: encode + decode of one 300-frame person (vae_bench.cpp).
const Benchmark& vae_benchmark();

// The generation benchmark: text to N people, against a uniform baseline (generate_bench.cpp).
const Benchmark& generate_benchmark();

// The corpus-building benchmark (corpus_bench.cpp).
const Benchmark& corpus_benchmark();

// The retargeting (inverse kinematics) benchmark (retarget_bench.cpp).
const Benchmark& retarget_benchmark();

// The simulator benchmark: kinematic scoring, physics, rendering (sim_bench.cpp).
const Benchmark& sim_benchmark();

// The bridge benchmark: throughput against raw cppzmq, fan-out, latency (bridge_bench.cpp).
const Benchmark& bridge_benchmark();

// Every registered benchmark, in a fixed order.
const std::vector<Benchmark>& benchmarks();

}  // namespace umf::bench
