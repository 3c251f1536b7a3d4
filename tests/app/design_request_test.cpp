// The design request an outside simulation receives carries the design, its --set texts and the resolved config
// with the design applied, so a driver script needs nothing else to build its own deck.
#include "study/design_request.hpp"

#include <gtest/gtest.h>

#include <random>

#include "app/config.hpp"
#include "study/read_spec.hpp"

namespace {

using namespace liftopt;

TEST(DesignRequest, HoldsTheDesignItsSetTextsAndTheResolvedConfigWithTheDesignApplied) {
  const study::SpecSource source = app::load_config_source(LIFTOPT_SOURCE_DIR "/configs/tehran_lab_mill.toml");
  const study::MillSpec base = study::read_spec(source);
  const study::MillSpace space = study::mill_space(base, [](const optimizer::Design&) { return std::string(); });
  std::mt19937_64 rng(3);
  const optimizer::Design d = space.space.random(rng);
  const nlohmann::json j = study::design_request_json(source, space, d, 8817, {"net_power:min"});
  EXPECT_EQ(j["seed"], 8817u);
  EXPECT_EQ(j["objectives"], nlohmann::json::array({"net_power:min"}));
  ASSERT_TRUE(j["design"].is_object());
  ASSERT_TRUE(j["set"].is_array());
  EXPECT_EQ(j["set"].size(), j["design"].size());
  EXPECT_EQ(j["resolved_config"]["run"]["seed"], 8817u);
  EXPECT_TRUE(j["config"].get<std::string>().ends_with("configs/tehran_lab_mill.toml"));
  ASSERT_TRUE(j["design"].contains("lifters.count"));
  EXPECT_EQ(j["resolved_config"]["lifters"]["count"], j["design"]["lifters.count"]);
  EXPECT_EQ(j["set"][0], "lifters.count=" + j["design"]["lifters.count"].dump());
}

}  // namespace
