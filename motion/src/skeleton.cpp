// The SMPL 22-joint skeleton tables (see skeleton.h).
#include "umf/motion/skeleton.h"

namespace umf {

const std::array<std::string_view, kNumJoints> kJointNames = {
    "pelvis",         "left_hip",       "right_hip",   "spine1",      "left_knee",
    "right_knee",     "spine2",         "left_ankle",  "right_ankle", "spine3",
    "left_foot",      "right_foot",     "neck",        "left_collar", "right_collar",
    "head",           "left_shoulder",  "right_shoulder", "left_elbow", "right_elbow",
    "left_wrist",     "right_wrist"};

const std::array<int, kNumJoints> kParents = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7,
                                              8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19};

const std::array<std::array<int, 6>, 5> kKinematicChains = {{
    {0, 2, 5, 8, 11, -1},
    {0, 1, 4, 7, 10, -1},
    {0, 3, 6, 9, 12, 15},
    {9, 14, 17, 19, 21, -1},
    {9, 13, 16, 18, 20, -1},
}};
const std::array<int, 5> kKinematicChainLengths = {5, 5, 6, 5, 5};

const std::array<int, kNumJoints> kMirror = {0,  2,  1,  3,  5,  4,  6,  8,  7,  9,  11,
                                             10, 12, 14, 13, 15, 17, 16, 19, 18, 21, 20};

// HumanML3D t2m_raw_offsets (frame H: Y-up, +Z forward, +X the person's left).
const std::array<Eigen::Vector3d, kNumJoints> kRestDirections_H = {
    Eigen::Vector3d(0, 0, 0),  Eigen::Vector3d(1, 0, 0),  Eigen::Vector3d(-1, 0, 0),
    Eigen::Vector3d(0, 1, 0),  Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, -1, 0),
    Eigen::Vector3d(0, 1, 0),  Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, -1, 0),
    Eigen::Vector3d(0, 1, 0),  Eigen::Vector3d(0, 0, 1),  Eigen::Vector3d(0, 0, 1),
    Eigen::Vector3d(0, 1, 0),  Eigen::Vector3d(1, 0, 0),  Eigen::Vector3d(-1, 0, 0),
    Eigen::Vector3d(0, 0, 1),  Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, -1, 0),
    Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, -1, 0),
    Eigen::Vector3d(0, -1, 0)};

// |p_j - p_parent(j)| of skeleton_example_h3d.npy rows 0..21 (tests check them against the file).
const std::array<double, kNumJoints> kRestBoneLengths_m = {
    0.0,                 0.10307396801404012, 0.10988336793155128, 0.13156824272391562,
    0.39362320104637244, 0.3901882263567628,  0.14319021469648505, 0.43243308125288354,
    0.4256433445515134,  0.057364735143330216, 0.14338181866410357, 0.1494190728208926,
    0.2193600528916467,  0.137486767617009,   0.1433828328285533,  0.10303921946937832,
    0.13161404584007272, 0.12298437803931866, 0.2568400048098033,  0.2630917441711329,
    0.2660117216252147,  0.2698764031509594};

std::optional<int> joint_index(std::string_view name) {
  for (int j = 0; j < kNumJoints; ++j)
    if (kJointNames[j] == name) return j;
  return std::nullopt;
}

}  // namespace umf
