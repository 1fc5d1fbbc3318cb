// Tests for interactions.cpp: two-person clips are physically valid (bone lengths, ground, feet,
// jerk, joint ranges), keep people apart except at the declared contact parts, describe both
// roles, and come out the same for the same seed.
#include "umf/generator/corpus/interactions.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <set>

#include "test_paths.h"
#include "umf/generator/corpus/build.h"
#include "umf/generator/corpus/captions.h"
#include "umf/generator/corpus/validity.h"
#include "umf/generator/text/vocab.h"
#include "umf/motion/error.h"
#include "umf/motion/metrics.h"

namespace umf::corpus {
namespace {

constexpr int kSeeds = 8;  // clips per interaction (30 pass too; kept small for speed)

// The capsule kinds a clip declares as allowed to touch the partner.
std::vector<CapsuleKind> contact_kinds(const GeneratedClip& clip) {
  std::vector<CapsuleKind> kinds;
  if (!clip.scene.source.contains("contact_parts")) return kinds;
  for (const auto& part : clip.scene.source["contact_parts"]) {
    const std::string name = part.get<std::string>();
    if (name == "forearm")
      kinds.push_back(CapsuleKind::kForearm);
    else if (name == "upper_arm")
      kinds.push_back(CapsuleKind::kUpperArm);
    else
      ADD_FAILURE() << "unknown contact part " << name;
  }
  return kinds;
}

const std::set<std::string>& contact_interactions() {
  static const std::set<std::string> names = {"handshake", "hug",       "high_five",
                                              "push",      "hand_over"};
  return names;
}

TEST(CorpusInteractionsTest, EveryInteractionIsValidAndDescribesBothRoles) {
  const text::Vocab vocab = text::Vocab::load(test::bundled_vocab_path());
  ASSERT_GE(composed_interactions().size(), 13u);
  for (const std::string& name : composed_interactions()) {
    double worst_clearance = 1e9, worst_slide = 0.0, worst_jitter = 0.0, worst_skate = 0.0;
    for (int64_t i = 0; i < kSeeds; ++i) {
      nn::Rng rng(clip_seed(5, i));
      const InteractionResult r = generate_interaction(rng, name);
      const GeneratedClip& clip = r.clip;
      SCOPED_TRACE(name + " seed " + std::to_string(i));
      ASSERT_EQ(clip.scene.num_people(), 2);
      const int64_t frames = clip.scene.people[0].num_frames();
      EXPECT_EQ(frames, clip.scene.people[1].num_frames());
      for (const Motion& m : clip.scene.people) {
        EXPECT_EQ(m.fps, 30.0);
        EXPECT_GE(m.duration_s(), kMinClipSeconds - 1e-9);
        EXPECT_LE(m.duration_s(), kMaxClipSeconds + 1e-9);
        const MotionMetrics metrics = motion_metrics(m);
        EXPECT_LE(metrics.bone_length_range_max_m, 1e-4);
        EXPECT_GE(metrics.min_z_m, -1e-6);
        EXPECT_LE(metrics.skating_ratio, 0.05);
        EXPECT_LE(metrics.planted_slide_mean_mm, 2.0);
        EXPECT_LE(metrics.jitter_mean_m_per_s3, 150.0);
        worst_slide = std::max(worst_slide, metrics.planted_slide_mean_mm);
        worst_jitter = std::max(worst_jitter, metrics.jitter_mean_m_per_s3);
        worst_skate = std::max(worst_skate, metrics.skating_ratio);
      }
      // joint ranges of every generated pose
      ASSERT_EQ(r.poses.size(), 2u);
      ASSERT_EQ(r.characters.size(), 2u);
      for (int p = 0; p < 2; ++p) {
        ASSERT_EQ(static_cast<int64_t>(r.poses[p].size()), frames);
        int bad_frames = 0;
        for (size_t f = 0; f < r.poses[p].size(); ++f) {
          const std::vector<int> bad = pose_range_violations(r.poses[p][f], 1.0);
          if (!bad.empty() && bad_frames++ == 0)
            ADD_FAILURE() << "person " << p << " frame " << f << ": joint " << bad[0]
                          << " out of range";
        }
        EXPECT_GE(r.characters[p].height_factor, kMinHeightFactor);
        EXPECT_LE(r.characters[p].height_factor, kMaxHeightFactor);
      }
      // separation: contact parts left out, everything else apart
      const std::vector<CapsuleKind> kinds = contact_kinds(clip);
      EXPECT_EQ(!kinds.empty(), contact_interactions().count(name) > 0 ||
                                    (name == "punch_dodge" &&
                                     clip.actions[1][0]["params"]["defense"] == "block"));
      SeparationOptions options;
      options.exclude_kinds = kinds;
      const double clearance = scene_separation(clip.scene, options).min_clearance_m;
      EXPECT_GT(clearance, kinds.empty() ? 0.05 : 0.02);
      worst_clearance = std::min(worst_clearance, clearance);
      // both roles, with their names and parameters
      ASSERT_EQ(clip.actions.size(), 2u);
      std::set<std::string> roles;
      for (const auto& person : clip.actions) {
        ASSERT_TRUE(person.is_array() && !person.empty());
        for (const auto& action : person) {
          EXPECT_TRUE(action.contains("name") && action.contains("params"));
          roles.insert(action.at("role").get<std::string>());
        }
      }
      EXPECT_EQ(roles.size(), name == "wave_at_each_other" || name == "bow_to_each_other" ||
                                      name == "dance_facing"
                                  ? 1u
                                  : 2u);
      EXPECT_GE(clip.scene.texts.size(), 3u);
      for (const std::string& caption : clip.scene.texts)
        EXPECT_TRUE(vocab.encode(caption).unknown.empty()) << caption;
      EXPECT_EQ(clip.scene.source["kind"], "umf-corpus");
      EXPECT_EQ(clip.scene.source["generator"], "interaction");
      EXPECT_EQ(clip.scene.source["interaction"], name);
    }
    std::printf("  %-20s clearance %.3f m, slide %.3f mm, jitter %5.1f m/s^3, skating %.3f\n",
                name.c_str(), worst_clearance, worst_slide, worst_jitter, worst_skate);
  }
}

TEST(CorpusInteractionsTest, EveryCaptionTemplateExpansionIsInTheVocabulary) {
  const text::Vocab vocab = text::Vocab::load(test::bundled_vocab_path());
  for (const std::string& name : composed_interactions()) {
    const std::vector<std::string> templates = interaction_caption_templates(name);
    EXPECT_FALSE(templates.empty()) << name;
    std::set<std::string> unknown;
    for (const std::string& pattern : templates)
      for (const std::string& caption : all_expansions(pattern))
        for (const std::string& word : vocab.encode(caption).unknown) unknown.insert(word);
    for (const std::string& word : unknown) ADD_FAILURE() << name << ": unknown word '" << word << "'";
  }
  EXPECT_THROW(interaction_caption_templates("juggle"), Error);
}

TEST(CorpusInteractionsTest, SameSeedGivesTheSameClip) {
  for (const std::string& name : composed_interactions()) {
    nn::Rng r1(clip_seed(9, 3)), r2(clip_seed(9, 3));
    const GeneratedClip a = generate_interaction_clip(r1, name);
    const GeneratedClip b = generate_interaction_clip(r2, name);
    ASSERT_EQ(a.scene.num_people(), b.scene.num_people()) << name;
    for (int p = 0; p < a.scene.num_people(); ++p)
      EXPECT_TRUE(a.scene.people[p].p_W == b.scene.people[p].p_W) << name;
    EXPECT_EQ(a.scene.texts, b.scene.texts) << name;
    EXPECT_EQ(a.actions, b.actions) << name;
  }
}

TEST(CorpusInteractionsTest, RandomAndUnknownNames) {
  nn::Rng rng(1);
  const GeneratedClip clip = generate_interaction_clip(rng);
  const std::string name = clip.scene.source["interaction"];
  EXPECT_NE(std::find(composed_interactions().begin(), composed_interactions().end(), name),
            composed_interactions().end());
  EXPECT_THROW(generate_interaction_clip(rng, "juggle"), Error);
}

// Regression: clips 451, 2487 and 4571 of the seed-1 corpus (walk_side_by_side) skated 0.056..
// 0.067 (limit 0.05): slow walks (0.9..1.12 m/s) of small characters. Many side-by-side walks
// and follows now stay well under the limit.
TEST(CorpusInteractionsTest, TravelTogetherDoesNotSkate) {
  double worst = 0.0;
  for (const char* name : {"walk_side_by_side", "follow"})
    for (uint64_t seed = 0; seed < 60; ++seed) {
      nn::Rng rng(seed);
      const GeneratedClip clip = generate_interaction_clip(rng, name, 1);
      for (const Motion& person : clip.scene.people) {
        const MotionMetrics m = motion_metrics(person);
        EXPECT_LE(m.skating_ratio, 0.03) << name << " seed " << seed;
        worst = std::max(worst, m.skating_ratio);
      }
    }
  std::printf("travel together: worst skating %.4f\n", worst);
}

// Regression: clip 17151 of the seed-1 corpus, a hug, brought the torsos 0.0178 m close (limit
// 0.02 with the arms left out); 4 of 400 hugs did. The pelvises now stay 0.41..0.45 m apart.
TEST(CorpusInteractionsTest, HugKeepsTheTorsosApart) {
  const GeneratedClip reported = corpus_generate_clip(1, 17151);
  ASSERT_EQ(reported.scene.source["interaction"], "hug");
  EXPECT_TRUE(clip_validity(reported.scene).valid());
  double worst = 1.0;
  for (int64_t i = 0; i < 60; ++i) {
    nn::Rng rng(clip_seed(77, i));
    const ClipValidity v = clip_validity(generate_interaction_clip(rng, "hug", 1).scene);
    EXPECT_TRUE(v.contact);
    EXPECT_GE(v.min_clearance_m, 0.02) << i;
    worst = std::min(worst, v.min_clearance_m);
  }
  std::printf("hug: worst clearance %.4f m\n", worst);
}

}  // namespace
}  // namespace umf::corpus
