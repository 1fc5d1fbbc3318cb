// The order S-Flow is trained to place a scene's further persons in, beyond the paper's random
// one (FlowConfig::response_order).
//
// Why: S-Flow's reaction path starts at the context C, so a responder is close to a function of
// the persons before it; where the data put it on either side of them with equal odds (a line of
// three in a random order: the leader at either end or in the middle) the flow learns the mean,
// which is on the leader (docs/BENCHMARKS.md, "S-Flow's context"). The spatial order makes each
// responder one place: the leader is a person with nobody to its left or behind it (the leftmost
// of a line, the last of a file; anyone of a ring or a facing pair), and the others follow
// nearest first, ties going clockwise from the leader's left.
//
// Positions are each person's pelvis on the floor in the leader's frame at a window's first row
// (H axes: x = the leader's left, z = its forward; metres), the leader at the origin.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace umf::flow {

// Leaders whose score is within this of the least score of a window are all leaders.
inline constexpr double kLeaderTolerance_m = 0.25;
// Persons whose distances to the leader differ by less than this are placed clockwise.
inline constexpr double kOrderTie_m = 0.25;

// How far the others stand to the leader's left and behind it, summed (metres; 0: nobody).
// p_L (n, the leader first at the origin).
double leader_score(const std::vector<Eigen::Vector2d>& p_L);

// The others' indices (1..n-1) in the spatial order: nearest the leader first; among those within
// kOrderTie_m of the nearest distance left, the first clockwise from the leader's left (+x).
std::vector<int> spatial_order(const std::vector<Eigen::Vector2d>& p_L);

// Which of a window's choices of leader are leaders in the spatial order, from their scores:
// every score within kLeaderTolerance_m of the least.
std::vector<bool> spatial_leaders(const std::vector<double>& scores);

}  // namespace umf::flow
