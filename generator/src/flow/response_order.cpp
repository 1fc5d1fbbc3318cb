// The spatial order of S-Flow's responders (response_order.h).
#include "umf/generator/flow/response_order.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace umf::flow {
namespace {

// The angle from the leader's left (+x) clockwise seen from above (+y up: left, forward, right,
// behind), in [0, 2 pi).
double clockwise_from_left(const Eigen::Vector2d& p) {
  // (x, z) = (left, forward): the bearing from +x towards +z is clockwise from above
  double a = std::atan2(p.y(), p.x());
  if (a < 0) a += 2 * std::numbers::pi;
  return a;
}

}  // namespace

double leader_score(const std::vector<Eigen::Vector2d>& p_L) {
  double score = 0;
  for (size_t i = 1; i < p_L.size(); ++i)
    score += std::max(0.0, p_L[i].x()) + std::max(0.0, -p_L[i].y());
  return score;
}

std::vector<int> spatial_order(const std::vector<Eigen::Vector2d>& p_L) {
  std::vector<int> left;
  for (int i = 1; i < static_cast<int>(p_L.size()); ++i) left.push_back(i);
  std::vector<int> order;
  while (!left.empty()) {
    double nearest = INFINITY;
    for (int i : left) nearest = std::min(nearest, p_L[i].norm());
    int pick = -1;
    for (int i : left) {
      if (p_L[i].norm() >= nearest + kOrderTie_m) continue;
      if (pick < 0 || clockwise_from_left(p_L[i]) < clockwise_from_left(p_L[pick])) pick = i;
    }
    order.push_back(pick);
    left.erase(std::find(left.begin(), left.end(), pick));
  }
  return order;
}

std::vector<bool> spatial_leaders(const std::vector<double>& scores) {
  const double least = scores.empty() ? 0 : *std::min_element(scores.begin(), scores.end());
  std::vector<bool> leaders(scores.size());
  for (size_t i = 0; i < scores.size(); ++i) leaders[i] = scores[i] <= least + kLeaderTolerance_m;
  return leaders;
}

}  // namespace umf::flow
