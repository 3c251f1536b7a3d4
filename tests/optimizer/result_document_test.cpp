#include "optimizer/result_document.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"

namespace opt = liftopt::optimizer;

namespace {

const std::vector<std::string> kObjectives = {"net_power:min", "kinetic_energy:max"};

std::string problems_of(const std::string& text) {
  try {
    (void)opt::read_result_document(text, "result.json", kObjectives);
  } catch (const liftopt::core::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ResultDocument, MeansAreMinimisedAndAPlainNumberHasAnUnknownStandardError) {
  const auto r = opt::read_result_document(
      R"({"objectives": {"net_power": {"mean": 812.5, "stderr": 3.25}, "kinetic_energy": 5.5, "unused": 1}, "extra": {"deck": "a"}})",
      "result.json", kObjectives);
  ASSERT_TRUE(r.ok);
  ASSERT_EQ(r.evaluation.means.size(), 2u);
  EXPECT_EQ(r.evaluation.means[0], 812.5);
  EXPECT_EQ(r.evaluation.stderrs[0], 3.25);
  EXPECT_EQ(r.evaluation.means[1], -5.5);  // maximised: negated for the search
  EXPECT_TRUE(std::isnan(r.evaluation.stderrs[1]));
  EXPECT_EQ(r.evaluation.extra_json, R"({"deck":"a"})");
}

TEST(ResultDocument, AnErrorDocumentIsAFailedEvaluationWithItsReason) {
  const auto r = opt::read_result_document(R"({"error": "solver diverged"})", "result.json", kObjectives);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error, "solver diverged");
}

TEST(ResultDocument, EachMalformedDocumentNamesTheFileAndTheKey) {
  EXPECT_NE(problems_of("{not json").find("result.json: not valid JSON"), std::string::npos);
  EXPECT_NE(problems_of("[1, 2]").find("the result is an array"), std::string::npos);
  EXPECT_NE(problems_of("{}").find("no \"objectives\" object"), std::string::npos);
  EXPECT_NE(problems_of(R"({"objectives": {"net_power": 1}})").find("objectives.kinetic_energy: missing"), std::string::npos);
  EXPECT_NE(problems_of(R"({"objectives": {"net_power": "x", "kinetic_energy": 1}})").find("objectives.net_power: is a string"),
            std::string::npos);
  EXPECT_NE(problems_of(R"({"objectives": {"net_power": {"mean": 1, "stderr": -2}, "kinetic_energy": 1}})").find("objectives.net_power.stderr: -2"),
            std::string::npos);
  EXPECT_NE(problems_of(R"({"objectives": {"net_power": {"stderr": 2}, "kinetic_energy": 1}})").find("objectives.net_power.mean: missing"),
            std::string::npos);
  EXPECT_NE(problems_of(R"({"error": 3})").find("\"error\" is a number"), std::string::npos);
}

TEST(ResultDocument, ObjectiveNamesSplitIntoNameAndSense) {
  EXPECT_EQ(opt::bare_objective_name("net_power:min"), "net_power");
  EXPECT_EQ(opt::bare_objective_name("f1"), "f1");
  EXPECT_TRUE(opt::objective_is_maximised("kinetic_energy:max"));
  EXPECT_FALSE(opt::objective_is_maximised("f1:min"));
}
