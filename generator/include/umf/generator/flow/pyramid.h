// P-Flow's pyramid over the latent token axis (../shared/docs/UMF-method.md, section 3).
//
// A latent is P = side * side tokens of R channels, (P, R) row-major, the tokens laid out on a
// side x side grid row by row (p = 16: a 4 x 4 grid). Down = 2 x 2 average pooling of the grid,
// Up = nearest (each token copied into its 2 x 2 block). K stages run at grid sides
// side / 2^(K-1), ..., side / 2, side; stage k covers the flow times [s_k, e_k] with s_0 = 0,
// e_{K-1} = 1 and e_{k-1} = 2 s_k / (1 + s_k), the end that makes the jump to stage k exact:
//
//   training, stage k, clean z, noise n ~ N(0, I) at stage k's side, t' in [0, 1):
//     end    = e_k Down_k(z) + (1 - e_k) n
//     start  = s_k Up(Down_{k-1}(z)) + (1 - s_k) n          (start = n for k = 0)
//     x      = t' end + (1 - t') start,  t = s_k + t' (e_k - s_k),  target = end - start
//   jump k-1 -> k (sampling):
//     x <- (s_k / e_{k-1}) Up(x) + alpha_k eps,  alpha_k = sqrt(3) (1 - s_k) / 2,
//     eps per 2 x 2 block and channel ~ N(0, Sigma), Sigma = 1 on the diagonal, -1/3 off it,
//   so that a stage-(k-1) end point becomes s_k Up(Down z) + noise of covariance (1 - s_k)^2 I in
//   every block: exactly stage k's start.
#pragma once

#include <vector>

#include "umf/generator/nn/rng.h"

namespace umf::flow {

// Down: (side^2, R) -> ((side/2)^2, R), the mean of each 2 x 2 block; side even.
std::vector<float> grid_down(const std::vector<float>& x, int side, int R);
// Up: (side^2, R) -> ((2 side)^2, R), every token copied into its block.
std::vector<float> grid_up(const std::vector<float>& x, int side, int R);
// Down repeated from `side` to `to_side` (side / 2^m, m >= 0): (side^2, R) -> (to_side^2, R).
std::vector<float> grid_down_to(std::vector<float> x, int side, int to_side, int R);

// Stage times of a K-stage pyramid: start[k] = k / K (so that every stage spans a similar part of
// the flow), end[k - 1] = 2 start[k] / (1 + start[k]), end[K - 1] = 1.
struct PyramidSchedule {
  int full_side = 4;  // the grid side at full resolution (stage K - 1)
  std::vector<double> start, end;
  int stages() const { return static_cast<int>(start.size()); }
  int side(int k) const { return full_side >> (stages() - 1 - k); }  // stage k's grid side
};
// Throws umf::Error naming the problem when full_side is not divisible by 2^(K-1) or K < 1.
PyramidSchedule pyramid_schedule(int full_side, int stages);

// z (full_side^2, R) pooled down to stage k's side.
std::vector<float> down_to_stage(const std::vector<float>& z, const PyramidSchedule& s, int R,
                                 int k);

// A training example of stage k for the clean latent z (full_side^2, R) with the given noise
// (stage k's side^2, R) and t' in [0, 1]: the endpoints, the network input x, its time t and the
// velocity target (all at stage k's side).
struct StageExample {
  std::vector<float> start, end, x, target;
  double t = 0;
};
StageExample pyramid_example(const std::vector<float>& z, const std::vector<float>& noise,
                             const PyramidSchedule& s, int R, int k, double t_prime);

// The jump from stage k - 1 (x at its side) to stage k (k >= 1), with block-correlated noise
// drawn from rng.
std::vector<float> pyramid_jump(const std::vector<float>& x, const PyramidSchedule& s, int R,
                                int k, nn::Rng& rng);

}  // namespace umf::flow
