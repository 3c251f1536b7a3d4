#include <gtest/gtest.h>

#include <random>
#include <set>

#include "core/error.hpp"
#include "optimizer/design_space.hpp"

namespace opt = liftopt::optimizer;

namespace {

// A mill-like space without the mill: count 0..3, a profile only when count != 0, each profile's own size.
opt::DesignSpace conditional_space() {
  return opt::DesignSpace({{"count", opt::Integer{0, 3}, {}},
                           {"profile", opt::Categorical{{"bar", "wedge"}}, opt::WhenNonZero{"count"}},
                           {"bar_height", opt::Continuous{1, 2}, opt::WhenChoice{"profile", {"bar"}}},
                           {"wedge_angle", opt::Continuous{10, 40}, opt::WhenChoice{"profile", {"wedge"}}},
                           {"speed", opt::Continuous{0.5, 0.9}, {}}});
}

}  // namespace

TEST(DesignSpace, ConditionsNestAndCanonicalise) {
  const auto s = conditional_space();
  // count = 0: no profile, hence neither profile's parameters
  const opt::Design none{{0, 1, 1.7, 33, 0.6}};
  EXPECT_EQ(s.active(none), (std::vector<bool>{true, false, false, false, true}));
  const auto c = s.canonical(none);
  EXPECT_EQ(c.values, (std::vector<double>{0, 0, 1, 10, 0.6}));
  // two designs differing only in inactive values are the same design
  EXPECT_EQ(s.canonical(opt::Design{{0, 0, 1.2, 20, 0.6}}), c);
  EXPECT_EQ(opt::DesignHash{}(s.canonical(opt::Design{{0, 0, 1.2, 20, 0.6}})), opt::DesignHash{}(c));
  // wedge chosen: its angle active, the bar height canonical; integers rounded, values clamped
  const auto w = s.canonical(opt::Design{{2.4, 1, 1.9, 55, 0.7}});
  EXPECT_EQ(w.values, (std::vector<double>{2, 1, 1, 40, 0.7}));
  EXPECT_EQ(s.choice(w, "profile"), "wedge");
  EXPECT_EQ(s.to_json(w), R"({"count": 2, "profile": "wedge", "wedge_angle": 40, "speed": 0.7})");
}

TEST(DesignSpace, EncodingIsOneHotAndCellCentred) {
  const auto s = conditional_space();
  EXPECT_EQ(s.encoded_size(), 1 + 2 + 1 + 1 + 1);
  const auto z = s.encode(s.canonical(opt::Design{{3, 0, 1.5, 10, 0.9}}));
  // count 3 of 0..3 -> centre of the 4th of 4 cells (3.5/4); bar one-hot; wedge angle inactive -> 0
  EXPECT_DOUBLE_EQ(z[0], 3.5 / 4);
  EXPECT_DOUBLE_EQ(z[1], 1.0);
  EXPECT_DOUBLE_EQ(z[2], 0.0);
  EXPECT_DOUBLE_EQ(z[3], 0.5);
  EXPECT_DOUBLE_EQ(z[4], 0.0);
  EXPECT_DOUBLE_EQ(z[5], 1.0);
}

TEST(DesignSpace, LatinHypercubeFillsEveryStratum) {
  const opt::DesignSpace s({{"a", opt::Continuous{0, 1}, {}}, {"b", opt::Continuous{-2, 2}, {}},
                            {"n", opt::Integer{1, 10}, {}}});
  std::mt19937_64 rng(1);
  const auto lhs = s.latin_hypercube(10, rng);
  std::set<int> a, b, n;
  for (const auto& d : lhs) {
    a.insert(static_cast<int>(d.values[0] * 10));
    b.insert(static_cast<int>((d.values[1] + 2) / 4 * 10));
    n.insert(static_cast<int>(d.values[2]));
  }
  EXPECT_EQ(a.size(), 10u);
  EXPECT_EQ(b.size(), 10u);
  EXPECT_EQ(n.size(), 10u);  // 10 integer values, 10 strata: each value once
}

TEST(DesignSpace, ConstraintAndBadDefinitions) {
  const opt::DesignSpace s({{"a", opt::Continuous{0, 1}, {}}, {"b", opt::Continuous{0, 1}, {}}},
                           [](const opt::Design& d) { return d.values[0] + d.values[1] > 1 ? "a + b > 1" : ""; });
  EXPECT_EQ(s.invalid_reason(opt::Design{{0.7, 0.6}}), "a + b > 1");
  EXPECT_EQ(s.invalid_reason(opt::Design{{0.2, 0.6}}), "");
  EXPECT_NE(s.invalid_reason(opt::Design{{0.2}}), "");
  EXPECT_THROW(opt::DesignSpace({{"a", opt::Continuous{1, 0}, {}}}), liftopt::core::InputError);
  EXPECT_THROW(opt::DesignSpace({{"p", opt::Continuous{0, 1}, opt::WhenChoice{"q", {"x"}}}}),
               liftopt::core::InputError);
  EXPECT_THROW(opt::DesignSpace({{"q", opt::Categorical{{"x"}}, {}}, {"p", opt::Continuous{0, 1}, opt::WhenChoice{"q", {"y"}}}}),
               liftopt::core::InputError);
  EXPECT_THROW(s.index("c"), liftopt::core::InputError);
}

// The search's "same design": canonical first (inactive values never tell designs apart), then equal integers and
// categories and continuous values within same_design_tolerance of their range.
TEST(DesignSpace, SameDesignIgnoresInactiveValuesAndRoundoffOnly) {
  const auto s = conditional_space();
  const opt::Design bar{{2, 0, 1.5, 10, 0.6}};
  EXPECT_TRUE(s.same(bar, opt::Design{{2, 0, 1.5, 37, 0.6}}));  // the wedge angle is inactive for a bar
  EXPECT_TRUE(s.same(bar, opt::Design{{2, 0, 1.5 + 0.5e-6, 10, 0.6}}));  // within 1e-6 of the 1..2 range
  EXPECT_FALSE(s.same(bar, opt::Design{{2, 0, 1.5 + 2e-6, 10, 0.6}}));
  EXPECT_FALSE(s.same(bar, opt::Design{{3, 0, 1.5, 10, 0.6}}));
  EXPECT_FALSE(s.same(bar, opt::Design{{2, 1, 1.5, 10, 0.6}}));
  EXPECT_TRUE(s.same(bar, opt::Design{{2, 0, 1.5 + 0.5e-6, 10, 0.6}}, 1e-6));
  EXPECT_FALSE(s.same(bar, opt::Design{{2, 0, 1.5 + 0.5e-6, 10, 0.6}}, 0.0));

  opt::DesignSet set(s);
  EXPECT_TRUE(set.insert(bar));
  EXPECT_FALSE(set.insert(opt::Design{{2, 0, 1.5 + 1e-7, 22, 0.6 + 1e-8}}));
  EXPECT_TRUE(set.contains(opt::Design{{2, 0, 1.5, 40, 0.6}}));
  EXPECT_FALSE(set.contains(opt::Design{{2, 0, 1.6, 10, 0.6}}));
  EXPECT_TRUE(set.insert(opt::Design{{0, 1, 1.9, 33, 0.6}}));  // no bars: stored canonical
  EXPECT_TRUE(set.contains(opt::Design{{0, 0, 1.2, 20, 0.6}}));
  EXPECT_EQ(set.size(), 2u);
}

// Why a design is not one of the space names the variable, its value and what is allowed, and a value outside its
// domain is never the same design as the one clamping it would give (a stored invalid row is no twin of it).
TEST(DesignSpace, InvalidReasonNamesTheVariableItsValueAndWhatIsAllowed) {
  const auto s = conditional_space();
  EXPECT_EQ(s.invalid_reason(opt::Design{{2, 0, 1.5, 10, 0.95}}), "design variable 'speed' is outside its domain (got 0.95; allowed 0.5 to 0.9)");
  EXPECT_EQ(s.invalid_reason(opt::Design{{2.5, 0, 1.5, 10, 0.6}}), "design variable 'count' is not a whole number (got 2.5; allowed 0 to 3)");
  EXPECT_EQ(s.invalid_reason(opt::Design{{4, 0, 1.5, 10, 0.6}}), "design variable 'count' is outside its domain (got 4; allowed 0 to 3)");
  EXPECT_EQ(s.invalid_reason(opt::Design{{2, 2, 1.5, 10, 0.6}}),
            "design variable 'profile' holds no choice (got index 2; allowed 0 to 1: bar, wedge)");
  EXPECT_EQ(s.invalid_reason(opt::Design{{2, 0, 1.5, 37, 0.6}}),
            "design variable 'wedge_angle' is inactive in this design and holds another value than its canonical one (got 37; allowed 10)");
  const opt::Design too_fast{{2, 0, 1.5, 37, 0.95}};
  EXPECT_EQ(s.canonical_inactive(too_fast), (opt::Design{{2, 0, 1.5, 10, 0.95}}));
  EXPECT_EQ(s.invalid_reason(s.canonical_inactive(opt::Design{{2, 0, 1.5, 37, 0.6}})), "");
  EXPECT_FALSE(s.same(too_fast, s.canonical(too_fast)));
  opt::DesignSet set(s);
  EXPECT_TRUE(set.insert(too_fast));
  EXPECT_FALSE(set.contains(s.canonical(too_fast)));
  EXPECT_TRUE(set.contains(opt::Design{{2, 0, 1.5, 20, 0.95}}));
}
