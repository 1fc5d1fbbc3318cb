// Tests for dataset.cpp: the three layouts on tiny trees written here, samples, mirroring.
#include "umf/generator/data/dataset.h"

#include <gtest/gtest.h>

#include <fstream>

#include "fixtures.h"
#include "test_paths.h"
#include "umf/motion/error.h"
#include "umf/motion/importers.h"
#include "umf/motion/npy.h"
#include "umf/motion/scene_io.h"

namespace umf::data {
namespace {

namespace fs = std::filesystem;

void write_text(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

// A walking-like motion: the pelvis moves along +X at `speed_m_per_s`, every joint follows, with
// the HumanML3D rest skeleton's shape (so features and canonical frames are well defined).
Motion moving_motion(int64_t frames, double fps, double speed_m_per_s, double y_offset = 0) {
  Motion m(frames, fps);
  for (int64_t t = 0; t < frames; ++t) {
    Eigen::Vector3d p_pelvis(speed_m_per_s * t / fps, y_offset, 0.95);
    std::array<Eigen::Vector3d, kNumJoints> p;
    p[0] = p_pelvis;
    for (int j = 1; j < kNumJoints; ++j)
      p[j] = p[kParents[j]] + kRestBoneLengths_m[j] * yup_to_zup(kRestDirections_H[j]);
    for (int j = 0; j < kNumJoints; ++j) m.joint(t, j) = p[j].cast<float>();
  }
  return m;
}

// HumanML3D layout: new_joints/<id>.npy (Y-up, 20 fps), texts/<id>.txt, splits.
fs::path tiny_humanml3d_tree() {
  const fs::path root = test::scratch_dir() / "humanml3d";
  for (const char* id : {"000001", "000002"}) {
    const Motion m = moving_motion(40, 20.0, 1.0);
    NpyArray a;
    a.shape = {40, kNumJoints, 3};
    for (int64_t t = 0; t < 40; ++t)
      for (int j = 0; j < kNumJoints; ++j) {
        const Eigen::Vector3d p_H = zup_to_yup(m.joint_d(t, j));
        a.data.insert(a.data.end(), {p_H.x(), p_H.y(), p_H.z()});
      }
    fs::create_directories(root / "new_joints");
    npy_write(root / "new_joints" / (std::string(id) + ".npy"), a);
    write_text(root / "texts" / (std::string(id) + ".txt"),
               "a person walks forward and waves the left hand.#a/DET#0.0#0.0\n"
               "someone walks ahead.#someone/PRON#0.0#0.0\n");
  }
  write_text(root / "train.txt", "000001\n000002\n");
  write_text(root / "test.txt", "000002\n");
  return root;
}

// InterHuman layout: motions_processed/person1|person2/<id>.npy (T, 492), annots/<id>.txt.
fs::path tiny_interhuman_tree() {
  const fs::path root = test::scratch_dir() / "interhuman";
  for (int person = 0; person < 2; ++person) {
    // raw Z-up with the InterGen axes: W point (x, y, z) is raw (y, -x, z)
    const Motion m = moving_motion(31, 30.0, 0.5, person * 1.0);
    NpyArray a;
    a.shape = {31, kInterHumanColumns};
    a.data.assign(31 * kInterHumanColumns, 0.0);
    for (int64_t t = 0; t < 31; ++t)
      for (int j = 0; j < kNumJoints; ++j) {
        const Eigen::Vector3d p = m.joint_d(t, j);
        double* raw = &a.data[t * kInterHumanColumns + j * 3];
        raw[0] = p.y();
        raw[1] = -p.x();
        raw[2] = p.z();
      }
    const fs::path dir = root / "motions_processed" / (person == 0 ? "person1" : "person2");
    fs::create_directories(dir);
    npy_write(dir / "7.npy", a);
  }
  write_text(root / "annots" / "7.txt", "two people walk side by side.\nthe pair strolls.\n");
  write_text(root / "split" / "train.txt", "7\n");
  return root;
}

// Our corpus layout: motions/<id>.npz, texts/<id>.txt, splits.
fs::path tiny_corpus_tree() {
  const fs::path root = test::scratch_dir() / "corpus";
  Scene scene;
  scene.people = {moving_motion(400, 30.0, 1.2), moving_motion(400, 30.0, 1.2, 1.5)};
  fs::create_directories(root / "motions");
  scene_write(root / "motions" / "c0.npz", scene);
  write_text(root / "texts" / "c0.txt", "two people walk to the right.#two/NUM#0.0#0.0\n");
  write_text(root / "train.txt", "c0\n");
  return root;
}

TEST(DatasetTest, DetectsEachLayoutAndRejectsOthers) {
  EXPECT_EQ(detect_dataset(tiny_humanml3d_tree()), DatasetKind::kHumanMl3d);
  EXPECT_EQ(detect_dataset(tiny_interhuman_tree()), DatasetKind::kInterHuman);
  EXPECT_EQ(detect_dataset(tiny_corpus_tree()), DatasetKind::kCorpus);
  const fs::path empty = test::scratch_dir() / "empty";
  fs::create_directories(empty);
  EXPECT_THROW(detect_dataset(empty), Error);
  EXPECT_THROW(detect_dataset(empty / "missing"), Error);
}

TEST(DatasetTest, ReadsATinyHumanMl3dTree) {
  const DatasetIndex index = dataset_open(tiny_humanml3d_tree(), "train");
  ASSERT_EQ(index.ids, (std::vector<std::string>{"000001", "000002"}));
  const Scene clip = dataset_clip(index, 0);
  EXPECT_EQ(clip.fps(), 20.0);
  EXPECT_EQ(clip.texts.size(), 2u);
  // features at 30 fps: 40 frames at 20 fps last 1.95 s -> 59 frames -> 58 rows
  nn::Rng rng(1);
  SampleOptions options;
  options.mirror = false;
  const TrainingSample s = dataset_sample(index, 0, options, rng);
  ASSERT_EQ(s.persons.size(), 1u);
  EXPECT_EQ(s.persons[0].rows(), 58);
  EXPECT_FALSE(s.interaction);
  EXPECT_FALSE(s.text.empty());
  // canonical frame: first frame's pelvis above the origin, moving along +Z (facing) at 1 m/s
  EXPECT_NEAR(s.persons[0](0, 0), 0.f, 1e-5);
  EXPECT_NEAR(s.persons[0](0, 2), 0.f, 1e-5);
  EXPECT_NEAR(s.persons[0](0, kFeatureVelOffset + 2) * 30.0, 1.0, 1e-3);
}

TEST(DatasetTest, ReadsATinyInterHumanTreeWithBothPersons) {
  const DatasetIndex index = dataset_open(tiny_interhuman_tree(), "train");
  const Scene clip = dataset_clip(index, 0);
  ASSERT_EQ(clip.num_people(), 2);
  EXPECT_EQ(clip.texts.size(), 2u);
  // the raw axes turn back into W: person 1 stands 1 m to the left (+Y) of person 0
  EXPECT_NEAR(clip.people[1].joint(0, kPelvis).y() - clip.people[0].joint(0, kPelvis).y(), 1.0, 1e-5);
  nn::Rng rng(2);
  const TrainingSample s = dataset_sample(index, 0, SampleOptions{}, rng);
  EXPECT_TRUE(s.interaction);
  ASSERT_EQ(s.persons.size(), 2u);
  EXPECT_EQ(s.persons[0].rows(), 30);
}

TEST(DatasetTest, CorpusSamplesAreCroppedShuffledAndDeterministic) {
  const DatasetIndex index = dataset_open(tiny_corpus_tree(), "train");
  SampleOptions options;
  options.max_frames = 120;
  auto sample = [&](uint64_t seed) {
    nn::Rng rng(seed);
    return dataset_sample(index, 0, options, rng);
  };
  const TrainingSample a = sample(5), b = sample(5);
  ASSERT_EQ(a.persons.size(), 2u);
  EXPECT_EQ(a.persons[0].rows(), 120);
  EXPECT_EQ(a.person_order, b.person_order);
  EXPECT_EQ(a.mirrored, b.mirrored);
  EXPECT_TRUE(a.persons[0].isApprox(b.persons[0], 0.f));
  // over seeds, both person orders and both mirror states occur
  bool order_swapped = false, mirrored = false, plain = false;
  for (uint64_t seed = 0; seed < 16; ++seed) {
    const TrainingSample s = sample(seed);
    order_swapped |= s.person_order[0] == 1;
    mirrored |= s.mirrored;
    plain |= !s.mirrored;
    if (s.mirrored) {
      EXPECT_EQ(s.text, "two people walk to the left.");
    }
  }
  EXPECT_TRUE(order_swapped);
  EXPECT_TRUE(mirrored && plain);
}

TEST(DatasetTest, SplitIdsWithoutMotionAreAnError) {
  const fs::path root = tiny_humanml3d_tree();
  write_text(root / "val.txt", "000001\n999999\n");
  try {
    dataset_open(root, "val");
    FAIL() << "accepted a missing clip";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("999999"), std::string::npos) << e.what();
  }
  EXPECT_THROW(dataset_open(root, "nosuchsplit"), Error);
}

TEST(DatasetTest, MirrorCaptionSwapsSidesKeepingCase) {
  EXPECT_EQ(mirror_caption("Raises the Left hand, then turns right."),
            "Raises the Right hand, then turns left.");
  EXPECT_EQ(mirror_caption("spins clockwise; LEFT foot"), "spins counterclockwise; RIGHT foot");
  EXPECT_EQ(mirror_caption("leftover bright ideas"), "leftover bright ideas");  // whole words only
}

TEST(DatasetTest, MirroredRealClipKeepsItsShape) {
  UMF_REQUIRE_SHARED_DATA();
  Scene scene;
  scene.people = {test::humanml3d_fixture_W()};
  scene.texts = {"a man kicks with his left leg."};
  const Scene mirrored = scene_mirror(scene);
  EXPECT_EQ(mirrored.texts[0], "a man kicks with his right leg.");
  // the mirrored left foot is the reflected right foot
  const Motion& m = scene.people[0];
  const Motion& r = mirrored.people[0];
  for (int64_t t = 0; t < m.num_frames(); t += 10) {
    EXPECT_NEAR(r.joint(t, kLeftFoot).x(), m.joint(t, kRightFoot).x(), 1e-6);
    EXPECT_NEAR(r.joint(t, kLeftFoot).y(), -m.joint(t, kRightFoot).y(), 1e-6);
  }
}

TEST(DatasetTest, ResampleKeepsWholeRatioFramesAndInterpolates) {
  const Motion m = moving_motion(41, 20.0, 1.0);
  const Motion r = motion_resample(m, 30.0);
  EXPECT_EQ(r.num_frames(), 61);  // 2 s
  EXPECT_EQ(r.joint(3, kHead), m.joint(2, kHead));  // t = 0.1 s exactly
  EXPECT_NEAR(r.joint(1, kPelvis).x(), 1.0 / 30.0, 1e-6);
  const Motion down = motion_resample(m, 10.0);
  EXPECT_EQ(down.num_frames(), 21);
  EXPECT_EQ(down.joint(5, kPelvis), m.joint(10, kPelvis));
}

}  // namespace
}  // namespace umf::data
