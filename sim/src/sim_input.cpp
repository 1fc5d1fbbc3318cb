// Scene file -> humanoids + qpos / qvel (stored ones when they match, else retargeted here).
#include "umf/sim/sim_input.h"

#include "umf/motion/error.h"
#include "umf/retarget/hinges.h"

namespace umf {
namespace {

std::string person_prefix(int i) {
  std::string p = "p";
  p += std::to_string(i);
  p += '_';
  return p;
}

// Checks that member `name` is (N, T, width) and splits it per person.
std::vector<std::vector<double>> split_per_person(const Scene& scene, const std::string& name,
                                                  int64_t width, const std::string& where) {
  const NpyArray& a = scene.extra_arrays.at(name);
  const int64_t N = scene.num_people(), T = scene.num_frames();
  if (a.shape != std::vector<int64_t>{N, T, width})
    fail(where, name + " has shape " + npy_shape_text(a.shape) + ", expected (" +
                    std::to_string(N) + ", " + std::to_string(T) + ", " + std::to_string(width) +
                    ")");
  std::vector<std::vector<double>> out(N);
  for (int64_t i = 0; i < N; ++i)
    out[i].assign(a.data.begin() + i * T * width, a.data.begin() + (i + 1) * T * width);
  return out;
}

SimInput retarget_here(const Scene& scene, const std::filesystem::path& template_dir,
                       const std::string& where, const RetargetOptions& options) {
  SimInput in;
  in.retargeted = true;
  for (RetargetResult& r : retarget_scene(scene, options, template_dir, where)) {
    in.recipes.push_back(std::move(r.recipe));
    in.humanoids.push_back(std::move(r.humanoid));
    in.qpos.push_back(std::move(r.qpos));
    in.qvel.push_back(std::move(r.qvel));
    for (std::string& w : r.warnings) in.warnings.push_back(std::move(w));
  }
  return in;
}

}  // namespace

bool scene_has_qpos(const Scene& scene) { return scene.extra_arrays.count("qpos") > 0; }

SimInput sim_input_from_scene(const Scene& scene, const std::filesystem::path& template_dir,
                              const std::string& where, const RetargetOptions& options) {
  scene_validate(scene, where);
  if (!scene_has_qpos(scene)) return retarget_here(scene, template_dir, where, options);
  if (scene.extra_arrays.count("qvel") == 0) fail(where, "has qpos but no qvel");
  const auto stored = scene.extra_meta.find("humanoids");
  if (stored == scene.extra_meta.end() || !stored->is_array() ||
      static_cast<int>(stored->size()) != scene.num_people())
    fail(where, "has qpos but meta.json has no \"humanoids\" list of " +
                    std::to_string(scene.num_people()) + " MJCF documents");
  SimInput in;
  in.qpos = split_per_person(scene, "qpos", kHumanoidNq, where);
  in.qvel = split_per_person(scene, "qvel", kHumanoidNv, where);
  const auto recipes = scene.extra_meta.find("humanoid_recipes");
  const bool have_recipes = recipes != scene.extra_meta.end() && recipes->is_array() &&
                            static_cast<int>(recipes->size()) == scene.num_people();
  for (int i = 0; i < scene.num_people(); ++i) {
    HumanoidRecipe recipe =
        have_recipes ? recipe_from_json((*recipes)[i], where) : retarget_recipe(scene.people[i]);
    Humanoid h = humanoid_from_recipe(recipe, person_prefix(i), template_dir, where);
    in.recipes.push_back(std::move(recipe));
    const nlohmann::json& mjcf = (*stored)[i];
    if (!mjcf.is_string() || mjcf.get<std::string>() != h.mjcf) {
      SimInput again = retarget_here(scene, template_dir, where, options);
      again.warnings.insert(again.warnings.begin(),
                            where + ": person " + std::to_string(i) +
                                ": the stored humanoid differs from the one its joints give "
                                "(retargeted by another version); retargeted again");
      return again;
    }
    in.humanoids.push_back(std::move(h));
  }
  return in;
}

}  // namespace umf
