// Internal to the corpus code: a work-sharing loop over clip indices on a few threads.
#pragma once

#include <cstdint>
#include <functional>

namespace umf::corpus {

// Runs work(i) for every i in [0, count) on `threads` threads (0: one per core, never more
// threads than items), each taking the next unclaimed index. The first exception stops the
// items not yet started and is rethrown once every thread has finished. work must serialise
// its own shared state.
void parallel_for(int64_t count, int threads, const std::function<void(int64_t)>& work);

}  // namespace umf::corpus
