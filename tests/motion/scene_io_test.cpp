// Tests for scene_io.cpp: scene files round trip, their members and meta.json are as documented,
// every malformed member is reported with the file and member, failed writes leave nothing
// behind, and numpy reads what we write (and we read what numpy writes).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>

#include "python.h"
#include "test_paths.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"
#include "umf/motion/npz.h"
#include "umf/motion/scene_io.h"

namespace umf {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

// Person i, frame t, joint j, axis a holds 100 i + t + j / 4 + a / 2 (exact in float32).
float test_value(int i, int64_t t, int j, int a) {
  return 100.f * i + static_cast<float>(t) + 0.25f * j + 0.5f * a;
}

Scene make_scene(int people, int64_t frames, double fps) {
  Scene scene;
  for (int i = 0; i < people; ++i) {
    Motion m(frames, fps);
    for (int64_t t = 0; t < frames; ++t)
      for (int j = 0; j < kNumJoints; ++j)
        for (int a = 0; a < 3; ++a) m.joint(t, j)[a] = test_value(i, t, j, a);
    scene.people.push_back(std::move(m));
  }
  return scene;
}

NpyArray make_array(std::vector<int64_t> shape, DType dtype, std::vector<double> data) {
  NpyArray a;
  a.shape = std::move(shape);
  a.dtype = dtype;
  a.data = std::move(data);
  return a;
}

Scene rich_scene() {
  Scene s = make_scene(2, 5, 20.0);
  s.texts = {"two people wave", "a greeting"};
  s.seed = 42;
  s.model = "pflow-v1";
  s.source = {{"kind", "generated"}, {"steps", 8}};
  s.extra_meta = {{"note", "kept"}, {"retarget", {{"robot", "g1"}}}};
  s.extra_arrays["qpos"] = make_array({2, 5, 2}, DType::kFloat64, std::vector<double>(20, 0.125));
  s.extra_arrays["contact"] = make_array({2, 5}, DType::kFloat32, std::vector<double>(10, 1.0));
  return s;
}

void expect_same_scene(const Scene& a, const Scene& b) {
  ASSERT_EQ(a.num_people(), b.num_people());
  for (int i = 0; i < a.num_people(); ++i) {
    EXPECT_EQ(a.people[i].fps, b.people[i].fps);
    EXPECT_EQ(a.people[i].p_W, b.people[i].p_W) << "person " << i;
  }
  EXPECT_EQ(a.texts, b.texts);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.model, b.model);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.extra_meta, b.extra_meta);
  ASSERT_EQ(a.extra_arrays.size(), b.extra_arrays.size());
  for (const auto& [key, array] : a.extra_arrays) {
    ASSERT_TRUE(b.extra_arrays.count(key)) << key;
    EXPECT_EQ(array.shape, b.extra_arrays.at(key).shape) << key;
    EXPECT_EQ(array.dtype, b.extra_arrays.at(key).dtype) << key;
    EXPECT_EQ(array.data, b.extra_arrays.at(key).data) << key;
  }
}

std::vector<uint8_t> bytes_of(const std::string& s) { return {s.begin(), s.end()}; }

json meta_of(const ZipMembers& members) {
  const auto& bytes = members.at("meta.json");
  return json::parse(bytes.begin(), bytes.end());
}

size_t entries_in(const fs::path& dir) {
  return static_cast<size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

// Writes a valid scene as s.npz, applies `edit` to its members, and returns scene_read's error.
std::string read_error_after(const std::function<void(ZipMembers&)>& edit) {
  const fs::path path = test::scratch_dir() / "s.npz";
  scene_write(path, make_scene(2, 3, 30.0));
  ZipMembers members = zip_read_members(path);
  edit(members);
  zip_write_members(path, members);
  try {
    scene_read(path);
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "scene_read accepted the edited file";
  return "";
}

// An edit that replaces meta.json's key (or removes it, for a null json of kind discarded).
std::function<void(ZipMembers&)> set_meta(const std::string& key, const json& value) {
  return [key, value](ZipMembers& m) {
    json meta = meta_of(m);
    if (value.is_discarded())
      meta.erase(key);
    else
      meta[key] = value;
    m["meta.json"] = bytes_of(meta.dump());
  };
}

std::function<void(ZipMembers&)> set_array(const std::string& member, const NpyArray& a) {
  return [member, a](ZipMembers& m) { m[member] = npy_serialize(a); };
}

const json kRemove = json::value_t::discarded;

std::string write_error(const fs::path& path, const Scene& scene) {
  try {
    scene_write(path, scene);
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "scene_write accepted the scene";
  return "";
}


// ---- round trips and layout ----

TEST(SceneIoTest, RoundTrip) {
  const fs::path path = test::scratch_dir() / "rich.npz";
  const Scene scene = rich_scene();
  scene_write(path, scene);
  expect_same_scene(scene_read(path), scene);
  EXPECT_EQ(entries_in(path.parent_path()), 1u) << "temporary file left behind";
}

TEST(SceneIoTest, RoundTripDefaults) {
  const fs::path path = test::scratch_dir() / "plain.npz";
  const Scene scene = make_scene(1, 1, 30.0);
  scene_write(path, scene);
  const Scene back = scene_read(path);
  expect_same_scene(back, scene);
  EXPECT_FALSE(back.seed.has_value());
  EXPECT_EQ(back.model, "");
  EXPECT_TRUE(back.source.is_object());
}

TEST(SceneIoTest, RoundTripLargestSeed) {
  const fs::path path = test::scratch_dir() / "seed.npz";
  Scene scene = make_scene(1, 2, 30.0);
  scene.seed = std::numeric_limits<uint64_t>::max();
  scene_write(path, scene);
  EXPECT_EQ(scene_read(path).seed, scene.seed);
}

TEST(SceneIoTest, MembersAreAsDocumented) {
  const fs::path path = test::scratch_dir() / "rich.npz";
  scene_write(path, rich_scene());
  const ZipMembers members = zip_read_members(path);
  std::vector<std::string> names;
  for (const auto& [name, bytes] : members) names.push_back(name);
  EXPECT_EQ(names, (std::vector<std::string>{"contact.npy", "fps.npy", "joints.npy", "meta.json",
                                             "qpos.npy"}));
  const NpyArray joints = npy_parse(members.at("joints.npy"), "joints.npy");
  EXPECT_EQ(joints.dtype, DType::kFloat32);
  EXPECT_EQ(joints.shape, (std::vector<int64_t>{2, 5, 22, 3}));
  EXPECT_EQ(joints.data[((1 * 5 + 4) * 22 + 21) * 3 + 2], test_value(1, 4, 21, 2));
  const NpyArray fps = npy_parse(members.at("fps.npy"), "fps.npy");
  EXPECT_EQ(fps.dtype, DType::kFloat32);
  EXPECT_TRUE(fps.shape.empty());
  EXPECT_EQ(fps.data, std::vector<double>{20.0});
}

TEST(SceneIoTest, MetaJsonHasTheDocumentedKeys) {
  const fs::path path = test::scratch_dir() / "rich.npz";
  scene_write(path, rich_scene());
  const json meta = meta_of(zip_read_members(path));
  EXPECT_EQ(meta["format"], "umf.scene");
  EXPECT_EQ(meta["version"], 1);
  EXPECT_EQ(meta["texts"], json({"two people wave", "a greeting"}));
  EXPECT_EQ(meta["seed"], 42);
  EXPECT_EQ(meta["model"], "pflow-v1");
  EXPECT_EQ(meta["source"]["kind"], "generated");
  EXPECT_EQ(meta["frame"], "world: Z-up, X forward, Y left, metres, ground z = 0");
  ASSERT_EQ(meta["joint_names"].size(), 22u);
  EXPECT_EQ(meta["joint_names"][0], "pelvis");
  EXPECT_EQ(meta["joint_names"][21], "right_wrist");
  EXPECT_EQ(meta["parents"][0], -1);
  EXPECT_EQ(meta["parents"][21], 19);
  EXPECT_EQ(meta["note"], "kept");  // extra_meta at the top level
  scene_write(path, make_scene(1, 1, 30.0));
  const json plain = meta_of(zip_read_members(path));
  EXPECT_TRUE(plain["seed"].is_null());
  EXPECT_TRUE(plain["model"].is_null());
}

TEST(SceneIoTest, ReadsFloat64JointsAndOneElementFps) {
  const fs::path path = test::scratch_dir() / "s.npz";
  scene_write(path, make_scene(1, 2, 30.0));
  ZipMembers members = zip_read_members(path);
  NpyArray joints = npy_parse(members.at("joints.npy"), "joints.npy");
  joints.dtype = DType::kFloat64;
  members["joints.npy"] = npy_serialize(joints);
  members["fps.npy"] = npy_serialize(make_array({1}, DType::kFloat64, {25.0}));
  zip_write_members(path, members);
  const Scene scene = scene_read(path);
  EXPECT_EQ(scene.fps(), 25.0);
  EXPECT_EQ(scene.people[0].p_W, make_scene(1, 2, 30.0).people[0].p_W);
}

// ---- malformed files ----

TEST(SceneIoTest, ErrorMissingMembers) {
  for (const char* member : {"joints.npy", "fps.npy", "meta.json"}) {
    EXPECT_THAT(read_error_after([&](ZipMembers& m) { m.erase(member); }),
                HasSubstr(std::string("s.npz: missing member ") + member));
  }
}

TEST(SceneIoTest, ErrorJointsShape) {
  EXPECT_THAT(read_error_after(set_array("joints.npy", make_array({2, 5, 21, 3}, DType::kFloat32,
                                                                  std::vector<double>(630)))),
              HasSubstr("s.npz:joints.npy: shape (2, 5, 21, 3), expected (N, T, 22, 3)"));
  EXPECT_THAT(read_error_after(set_array(
                  "joints.npy", make_array({5, 22, 3}, DType::kFloat32, std::vector<double>(330)))),
              HasSubstr("s.npz:joints.npy: shape (5, 22, 3), expected (N, T, 22, 3)"));
  EXPECT_THAT(
      read_error_after(set_array("joints.npy", make_array({1, 0, 22, 3}, DType::kFloat32, {}))),
      HasSubstr("s.npz:joints.npy: shape (1, 0, 22, 3) holds no frames"));
  EXPECT_THAT(
      read_error_after(set_array("joints.npy", make_array({0, 4, 22, 3}, DType::kFloat32, {}))),
      HasSubstr("holds no people"));
}

TEST(SceneIoTest, ErrorTooManyPeople) {
  EXPECT_THAT(read_error_after(set_array("joints.npy", make_array({65, 1, 22, 3}, DType::kFloat32,
                                                                  std::vector<double>(65 * 66)))),
              HasSubstr("s.npz:joints.npy: shape (65, 1, 22, 3) holds 65 people, more than the "
                        "limit of 64"));
}

TEST(SceneIoTest, ErrorNonFiniteJointNamesFrameAndJoint) {
  NpyArray joints = make_array({1, 3, 22, 3}, DType::kFloat32, std::vector<double>(198, 0.5));
  joints.data[(1 * 22 + kRightHip) * 3 + 2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(read_error_after(set_array("joints.npy", joints)),
              HasSubstr("s.npz: person 0: non-finite joint position at frame 1, joint right_hip"));
}

TEST(SceneIoTest, ErrorFps) {
  EXPECT_THAT(read_error_after(set_array("fps.npy", make_array({2}, DType::kFloat32, {30, 30}))),
              HasSubstr("s.npz:fps.npy: shape (2,), expected a scalar ()"));
  EXPECT_THAT(read_error_after(set_array("fps.npy", make_array({}, DType::kFloat32, {0}))),
              HasSubstr("s.npz: person 0: fps 0 is outside"));
}

TEST(SceneIoTest, ErrorMetaNotJsonObject) {
  EXPECT_THAT(read_error_after([](ZipMembers& m) { m["meta.json"] = bytes_of("{\"format\": "); }),
              HasSubstr("s.npz:meta.json: invalid JSON"));
  EXPECT_THAT(read_error_after([](ZipMembers& m) { m["meta.json"] = bytes_of("[1, 2]"); }),
              HasSubstr("s.npz:meta.json: not a JSON object"));
  EXPECT_THAT(
      read_error_after([](ZipMembers& m) { m["meta.json"] = bytes_of("{\"a\": \"\xff\"}"); }),
      HasSubstr("s.npz:meta.json: invalid JSON"));  // not UTF-8
}

TEST(SceneIoTest, ErrorMetaFormatAndVersion) {
  EXPECT_THAT(read_error_after(set_meta("format", kRemove)),
              HasSubstr("s.npz:meta.json: missing key 'format'"));
  EXPECT_THAT(read_error_after(set_meta("format", "other")),
              HasSubstr("s.npz:meta.json: format is \"other\", expected \"umf.scene\""));
  EXPECT_THAT(read_error_after(set_meta("version", kRemove)), HasSubstr("missing key 'version'"));
  EXPECT_THAT(read_error_after(set_meta("version", "1")),
              HasSubstr("'version' must be an integer"));
  EXPECT_THAT(read_error_after(set_meta("version", 2)),
              HasSubstr("s.npz:meta.json: version 2 is newer than this reader (version 1)"));
}

TEST(SceneIoTest, ErrorMetaTypes) {
  EXPECT_THAT(read_error_after(set_meta("texts", "a text")),
              HasSubstr("s.npz:meta.json: 'texts' must be an array of strings"));
  EXPECT_THAT(read_error_after(set_meta("texts", json::array({"ok", 3}))),
              HasSubstr("'texts' must be an array of strings, found 3"));
  EXPECT_THAT(read_error_after(set_meta("seed", -1)),
              HasSubstr("s.npz:meta.json: 'seed' must be a non-negative integer or null, got -1"));
  EXPECT_THAT(read_error_after(set_meta("seed", "7")), HasSubstr("'seed' must be"));
  EXPECT_THAT(read_error_after(set_meta("seed", 1.5)), HasSubstr("'seed' must be"));
  EXPECT_THAT(read_error_after(set_meta("model", 3)),
              HasSubstr("s.npz:meta.json: 'model' must be a string or null, got 3"));
  EXPECT_THAT(read_error_after(set_meta("source", json::array())),
              HasSubstr("s.npz:meta.json: 'source' must be a JSON object"));
}

TEST(SceneIoTest, ErrorSkeletonOrFrameDiffers) {
  json names = json::array();
  for (auto n : kJointNames) names.push_back(std::string(n));
  names[3] = "chest";
  EXPECT_THAT(read_error_after(set_meta("joint_names", names)),
              HasSubstr("s.npz:meta.json: joint_names differ from this library's skeleton: entry "
                        "3 is \"chest\", expected \"spine1\""));
  EXPECT_THAT(read_error_after(set_meta("joint_names", json::array({"pelvis"}))),
              HasSubstr("'joint_names' must be an array of 22 strings"));
  json parents = kParents;
  parents[5] = 1;
  EXPECT_THAT(read_error_after(set_meta("parents", parents)),
              HasSubstr("s.npz:meta.json: parents differ from this library's skeleton: entry 5"));
  EXPECT_THAT(read_error_after(set_meta("frame", "Y-up")),
              HasSubstr("s.npz:meta.json: frame is \"Y-up\", expected"));
}

TEST(SceneIoTest, OptionalMetaKeysMayBeAbsent) {
  const fs::path path = test::scratch_dir() / "s.npz";
  scene_write(path, make_scene(1, 2, 30.0));
  ZipMembers members = zip_read_members(path);
  members["meta.json"] = bytes_of(R"({"format": "umf.scene", "version": 1})");
  zip_write_members(path, members);
  const Scene scene = scene_read(path);
  EXPECT_TRUE(scene.texts.empty());
  EXPECT_FALSE(scene.seed.has_value());
  EXPECT_TRUE(scene.extra_meta.empty());
}

TEST(SceneIoTest, ErrorUnexpectedMemberOrBadExtraArray) {
  EXPECT_THAT(read_error_after([](ZipMembers& m) { m["notes.txt"] = bytes_of("hi"); }),
              HasSubstr("s.npz: unexpected member 'notes.txt'"));
  EXPECT_THAT(read_error_after(
                  set_array("qpos.npy", make_array({2}, DType::kFloat64, {1.0, std::nan("")}))),
              HasSubstr("s.npz:qpos.npy: non-finite value at flat index 1"));
}

// ---- failed writes leave nothing behind ----

TEST(SceneIoTest, WriteInvalidSceneLeavesNothing) {
  const fs::path dir = test::scratch_dir();
  EXPECT_THAT(write_error(dir / "empty.npz", Scene{}), HasSubstr("empty.npz: scene has no people"));
  Scene nan_scene = make_scene(1, 2, 30.0);
  nan_scene.people[0].p_W[5] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THAT(write_error(dir / "nan.npz", nan_scene), HasSubstr("nan.npz: person 0: non-finite"));
  Scene uneven = make_scene(2, 2, 30.0);
  uneven.people[1] = make_scene(1, 3, 30.0).people[0];
  EXPECT_THAT(write_error(dir / "uneven.npz", uneven),
              HasSubstr("uneven.npz: person 1 has 3 frames"));
  EXPECT_EQ(entries_in(dir), 0u);
}

TEST(SceneIoTest, WriteFailureKeepsExistingFile) {
  const fs::path path = test::scratch_dir() / "keep.npz";
  scene_write(path, rich_scene());
  const std::vector<uint8_t> before = read_file_bytes(path);
  EXPECT_THROW(scene_write(path, Scene{}), Error);
  EXPECT_EQ(read_file_bytes(path), before);
  EXPECT_EQ(entries_in(path.parent_path()), 1u);
}

TEST(SceneIoTest, WriteRejectsBadExtras) {
  const fs::path dir = test::scratch_dir();
  Scene s = make_scene(1, 2, 30.0);
  s.extra_meta["texts"] = json::array();
  EXPECT_THAT(write_error(dir / "s.npz", s),
              HasSubstr("s.npz: extra_meta key 'texts' is reserved"));
  s = make_scene(1, 2, 30.0);
  s.extra_arrays["joints"] = make_array({}, DType::kFloat32, {1});
  EXPECT_THAT(write_error(dir / "s.npz", s), HasSubstr("s.npz: extra array name 'joints'"));
  s = make_scene(1, 2, 30.0);
  s.extra_arrays["qpos"] = make_array({2}, DType::kFloat64, {1, INFINITY});
  EXPECT_THAT(write_error(dir / "s.npz", s),
              HasSubstr("s.npz: extra array 'qpos' has a non-finite value at flat index 1"));
  s = make_scene(1, 2, 30.0);
  s.extra_arrays["qpos"] = make_array({3}, DType::kFloat64, {1, 2});
  EXPECT_THAT(write_error(dir / "s.npz", s), HasSubstr("s.npz:qpos.npy: "));
  s = make_scene(1, 2, 30.0);
  s.texts = {"bad \xff utf-8"};
  EXPECT_THAT(write_error(dir / "s.npz", s), HasSubstr("s.npz: cannot write meta.json"));
  EXPECT_THAT(write_error(dir / "missing" / "s.npz", make_scene(1, 1, 30.0)),
              HasSubstr("s.npz: cannot write: folder"));
  EXPECT_EQ(entries_in(dir), 0u);
}

// ---- interop with numpy ----

TEST(SceneIoNumpyTest, NumpyReadsOurScene) {
  UMF_REQUIRE_NUMPY();
  const fs::path dir = test::scratch_dir();
  scene_write(dir / "ours.npz", rich_scene());
  const std::string code = R"(
import sys, json, zipfile, numpy as np
path = sys.argv[1]
d = np.load(path)
j = d['joints']
assert j.dtype == np.float32 and j.shape == (2, 5, 22, 3), (j.dtype, j.shape)
i, t, k, a = np.meshgrid(np.arange(2), np.arange(5), np.arange(22), np.arange(3), indexing='ij')
assert np.array_equal(j, (100 * i + t + 0.25 * k + 0.5 * a).astype(np.float32))
assert d['fps'].dtype == np.float32 and d['fps'].shape == () and d['fps'] == 20
assert d['qpos'].dtype == np.float64 and d['qpos'].shape == (2, 5, 2)
assert d['contact'].dtype == np.float32
meta = json.loads(zipfile.ZipFile(path).read('meta.json').decode('utf-8'))
assert meta['format'] == 'umf.scene' and meta['version'] == 1, meta
assert meta['texts'] == ['two people wave', 'a greeting'] and meta['seed'] == 42
assert len(meta['joint_names']) == 22 and meta['parents'][0] == -1
)";
  EXPECT_EQ(test::run_python(dir, code, {dir / "ours.npz"}), 0);
}

TEST(SceneIoNumpyTest, ReadsSceneWrittenByNumpy) {
  UMF_REQUIRE_NUMPY();
  const fs::path dir = test::scratch_dir();
  const std::string code = R"(
import sys, json, zipfile, numpy as np
path = sys.argv[1]
i, t, k, a = np.meshgrid(np.arange(2), np.arange(4), np.arange(22), np.arange(3), indexing='ij')
joints = (100 * i + t + 0.25 * k + 0.5 * a).astype(np.float32)
np.savez_compressed(path, joints=joints, fps=np.float32(30), extra=np.ones((4, 2)))
meta = {'format': 'umf.scene', 'version': 1, 'texts': ['from numpy'], 'seed': None,
        'model': None, 'source': {'kind': 'python'}, 'custom': [1, 2]}
with zipfile.ZipFile(path, 'a') as z:
    z.writestr('meta.json', json.dumps(meta))
)";
  ASSERT_EQ(test::run_python(dir, code, {dir / "np.npz"}), 0);
  const Scene scene = scene_read(dir / "np.npz");
  EXPECT_EQ(scene.num_people(), 2);
  EXPECT_EQ(scene.num_frames(), 4);
  EXPECT_EQ(scene.fps(), 30.0);
  for (int i = 0; i < 2; ++i) EXPECT_EQ(scene.people[i].p_W, make_scene(2, 4, 30.0).people[i].p_W);
  EXPECT_EQ(scene.texts, std::vector<std::string>{"from numpy"});
  EXPECT_EQ(scene.source["kind"], "python");
  EXPECT_EQ(scene.extra_meta["custom"], json({1, 2}));
  EXPECT_EQ(scene.extra_arrays.at("extra").shape, (std::vector<int64_t>{4, 2}));
}

TEST(SceneIoTest, ReadsImportedHumanMl3dShapedScene) {
  UMF_REQUIRE_SHARED_DATA();
  // the fixture's (116, 22, 3) positions as one person: a realistic size through the whole path
  const NpyArray a = npy_read(test::shared_data_dir() / "humanml3d" / "000000_new_joints.npy");
  Scene scene;
  scene.people.emplace_back(116, 20.0);
  for (size_t i = 0; i < a.data.size(); ++i) scene.people[0].p_W[i] = static_cast<float>(a.data[i]);
  const fs::path path = test::scratch_dir() / "h3d.npz";
  scene_write(path, scene);
  const Scene back = scene_read(path);
  EXPECT_EQ(back.people[0].p_W, scene.people[0].p_W);
  EXPECT_EQ(back.fps(), 20.0);
}

}  // namespace
}  // namespace umf
