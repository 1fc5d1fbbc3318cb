// A work-sharing loop over clip indices (see parallel.h).
#include "parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace umf::corpus {

void parallel_for(int64_t count, int threads, const std::function<void(int64_t)>& work) {
  const int64_t wanted =
      threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
  const int n = static_cast<int>(std::max<int64_t>(1, std::min(wanted, count)));
  std::atomic<int64_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex mutex;  // guards error
  std::exception_ptr error;
  auto loop = [&] {
    try {
      for (int64_t i = next++; i < count && !failed; i = next++) work(i);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!error) error = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < n; ++t) pool.emplace_back(loop);
  loop();
  for (std::thread& thread : pool) thread.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace umf::corpus
