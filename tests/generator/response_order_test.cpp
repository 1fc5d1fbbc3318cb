// S-Flow's spatial order of a window's persons (response_order.h): who may lead, and who follows.
#include "umf/generator/flow/response_order.h"

#include <gtest/gtest.h>

#include <cmath>

namespace umf::flow {
namespace {

using V = Eigen::Vector2d;  // (x, z): the leader's left, its forward; metres

// A line of three facing +z, 1 m apart: seen from each person in turn.
std::vector<V> line_from(int who) {
  std::vector<V> p = {V(-1.0 * who, 0)};  // the leader, before shifting to the origin
  for (int i = 0; i < 3; ++i)
    if (i != who) p.push_back(V(-1.0 * i, 0));
  const V origin = p[0];
  for (V& q : p) q -= origin;
  return p;
}

TEST(ResponseOrderTest, OnlyTheLeftmostOfALineLeadsAndTheOthersFollowNearestFirst) {
  std::vector<double> scores;
  for (int who = 0; who < 3; ++who) scores.push_back(leader_score(line_from(who)));
  EXPECT_DOUBLE_EQ(scores[0], 0.0);  // the leftmost: the others on its right
  EXPECT_DOUBLE_EQ(scores[1], 1.0);  // the middle: one 1 m to its left
  EXPECT_DOUBLE_EQ(scores[2], 3.0);
  EXPECT_EQ(spatial_leaders(scores), (std::vector<bool>{true, false, false}));
  // from the leftmost: the one 1 m away, then the one 2 m away, whatever their window order
  EXPECT_EQ(spatial_order({V(0, 0), V(-2, 0.1), V(-1, -0.1)}), (std::vector<int>{2, 1}));
  EXPECT_EQ(spatial_order({V(0, 0), V(-1, 0.1), V(-2, -0.1)}), (std::vector<int>{1, 2}));
}

TEST(ResponseOrderTest, EveryoneOfARingLeadsAndTheNeighboursGoClockwiseFromTheLeft) {
  // four facing the centre 0.7 m ahead of the leader: the neighbours at its front left and front
  // right, the one across 1.4 m ahead; every person sees the same
  const std::vector<V> ring = {V(0, 0), V(-0.7, 0.7), V(0, 1.4), V(0.7, 0.7)};
  EXPECT_DOUBLE_EQ(leader_score(ring), 0.7);
  EXPECT_EQ(spatial_leaders({0.7, 0.7, 0.7, 0.7}), (std::vector<bool>(4, true)));
  // the neighbours are equally near: the left one first, then the right, then across
  EXPECT_EQ(spatial_order(ring), (std::vector<int>{3, 1, 2}));
}

TEST(ResponseOrderTest, AFacingPairHasTwoLeadersAFileOnlyItsLast) {
  EXPECT_DOUBLE_EQ(leader_score({V(0, 0), V(0.05, 0.9)}), 0.05);  // partner ahead
  // a chase: the chaser has the other ahead, the one chased has it 1.5 m behind
  const std::vector<double> file = {leader_score({V(0, 0), V(0, 1.5)}),
                                    leader_score({V(0, 0), V(0, -1.5)})};
  EXPECT_EQ(spatial_leaders(file), (std::vector<bool>{true, false}));
  // within the tolerance both lead: the least score and one 0.2 m above it
  EXPECT_EQ(spatial_leaders({0.3, 0.5, 0.3 + kLeaderTolerance_m + 0.01}),
            (std::vector<bool>{true, true, false}));
  EXPECT_EQ(spatial_order({V(0, 0)}), std::vector<int>{});
}

TEST(ResponseOrderTest, TiesGoClockwiseOnlyWithinTheTieDistance) {
  // right 1.0 m, left 1.2 m: tied, so the left goes first; left 1.4 m: the right is nearer
  EXPECT_EQ(spatial_order({V(0, 0), V(-1.0, 0), V(1.2, 0)}), (std::vector<int>{2, 1}));
  EXPECT_EQ(spatial_order({V(0, 0), V(-1.0, 0), V(1.0 + kOrderTie_m + 0.05, 0)}),
            (std::vector<int>{1, 2}));
  // behind comes last of all directions: right ahead of behind at the same distance
  EXPECT_EQ(spatial_order({V(0, 0), V(0, -1), V(-1, 0)}), (std::vector<int>{2, 1}));
}

}  // namespace
}  // namespace umf::flow
