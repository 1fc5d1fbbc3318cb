// Helpers shared by the ops_*.cpp files; private to umf::generator.
#pragma once

#include <Eigen/Core>
#include <cstddef>

namespace umf::nn::internal {

// Row-major float matrices over raw pointers (the layout of every activation and weight).
using MatRM = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MapRM = Eigen::Map<MatRM>;
using MapConstRM = Eigen::Map<const MatRM>;
// A column block of a row-major matrix (one attention head): rows are `stride` floats apart.
using MapStridedRM = Eigen::Map<MatRM, 0, Eigen::OuterStride<>>;
using MapConstStridedRM = Eigen::Map<const MatRM, 0, Eigen::OuterStride<>>;

// Below this many elements an elementwise loop runs on one thread (the fork costs more).
inline constexpr long kParallelMinElements = 1L << 15;

// Row offset helper: element (row, 0) of a (rows, cols) matrix, computed in size_t.
inline size_t at(long row, long cols) { return static_cast<size_t>(row) * static_cast<size_t>(cols); }

// dst[c] += sum_n src[n, c] for src (N, C), summing rows in increasing n (double accumulation)
// whatever the thread count: threads own column blocks, never rows.
void column_sum_add(float* dst, const float* src, int N, int C);

}  // namespace umf::nn::internal
