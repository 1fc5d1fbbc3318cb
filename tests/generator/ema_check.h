// A check shared by the trainers' EMA tests: a model file's weights are its checkpoint's average.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <vector>

#include "umf/generator/nn/params.h"
#include "umf/generator/nn/safetensors.h"

namespace umf::test {

// Every tensor of `store` (read from the model file) equals the checkpoint's "ema." tensor of
// that name, and most differ from the checkpoint's own (the last step's) weights.
inline void expect_model_holds_the_average(const nn::ParamStore& store,
                                           const std::filesystem::path& checkpoint_path) {
  const nn::SafetensorsFile checkpoint = nn::safetensors_read(checkpoint_path);
  int differing = 0;
  for (int i = 0; i < store.size(); ++i) {
    const nn::SafetensorsEntry* last = checkpoint.find(store.name(i));
    const nn::SafetensorsEntry* average = checkpoint.find("ema." + store.name(i));
    ASSERT_NE(last, nullptr) << store.name(i);
    ASSERT_NE(average, nullptr) << store.name(i);
    const std::vector<float> file(store.value(i), store.value(i) + store.numel(i));
    EXPECT_EQ(checkpoint.read(*average), file) << store.name(i);
    differing += checkpoint.read(*last) != file;
  }
  EXPECT_GT(differing, store.size() / 2);
}

}  // namespace umf::test
