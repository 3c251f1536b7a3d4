// The grinding model's pieces against closed forms: the population balance (CVODE) on systems with analytic
// solutions, the t10 -> tn family's values, the capture model's arithmetic and the rates from a synthetic spectrum.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numeric>

#include "core/units.hpp"
#include "objectives/grinding/appearance.hpp"
#include "objectives/grinding/breakage_rates.hpp"
#include "objectives/grinding/grinding.hpp"
#include "objectives/grinding/pbm.hpp"

namespace gr = liftopt::objectives::grinding;

namespace {

gr::BreakageKinetics empty_kinetics(int n) {
  gr::BreakageKinetics k;
  k.S_per_s.assign(static_cast<std::size_t>(n), 0.0);
  k.b.assign(static_cast<std::size_t>(n), std::vector<double>(static_cast<std::size_t>(n), 0.0));
  return k;
}

/// Kinetics of the default ore's classes with every class broken by events of index t10 at rate S_j.
gr::BreakageKinetics family_kinetics(const gr::Ore& ore, const gr::SizeClasses& c, double t10, double S) {
  gr::BreakageKinetics k = empty_kinetics(c.size());
  for (int j = 0; j + 1 < c.size(); ++j) {
    const gr::ClassBreakage cb = gr::class_breakage(ore.appearance, c, j, t10);
    k.S_per_s[static_cast<std::size_t>(j)] = S;
    for (int i = j + 1; i < c.size(); ++i) k.b[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = cb.into[static_cast<std::size_t>(i)];
  }
  return k;
}

}  // namespace

// One breaking class above the pan: m_0(t) = exp(-S t), the pan takes the rest.
TEST(GrindingPbm, SingleClassDecaysAsExpMinusSt) {
  gr::BreakageKinetics k = empty_kinetics(2);
  k.S_per_s[0] = 0.37;
  k.b[1][0] = 1;
  const auto states = gr::solve_batch(k, {1.0, 0.0}, {0.0, 0.5, 2.0, 10.0});
  for (const auto& s : states) {
    EXPECT_NEAR(s.mass_fraction[0], std::exp(-0.37 * s.time_s), 1e-9) << "t = " << s.time_s;
    EXPECT_NEAR(s.mass_fraction[1], 1 - std::exp(-0.37 * s.time_s), 1e-9);
  }
}

// Two breaking classes: class 0 (rate S0) sends f of its broken mass to class 1 (rate S1) and 1 - f to the pan;
// from m = (1, 0, 0): m0 = e^{-S0 t}, m1 = f S0 (e^{-S0 t} - e^{-S1 t}) / (S1 - S0).
TEST(GrindingPbm, TwoClassesFollowTheirAnalyticSolution) {
  const double S0 = 0.8, S1 = 0.15, f = 0.6;
  gr::BreakageKinetics k = empty_kinetics(3);
  k.S_per_s = {S0, S1, 0};
  k.b[1][0] = f, k.b[2][0] = 1 - f, k.b[2][1] = 1;
  for (const auto& s : gr::solve_batch(k, {1, 0, 0}, {0.3, 1, 4, 20})) {
    const double t = s.time_s;
    EXPECT_NEAR(s.mass_fraction[0], std::exp(-S0 * t), 1e-9);
    EXPECT_NEAR(s.mass_fraction[1], f * S0 * (std::exp(-S0 * t) - std::exp(-S1 * t)) / (S1 - S0), 1e-9) << "t = " << t;
  }
}

// Twenty classes with rates spanning four decades (a stiff system): the mass stays 1 to 1e-10 all along.
TEST(GrindingPbm, ConservesMassToOneInTenBillion) {
  gr::Ore ore;
  const gr::SizeClasses c = gr::size_classes(ore);
  gr::BreakageKinetics k = family_kinetics(ore, c, 0.2, 1.0);
  for (int j = 0; j + 1 < c.size(); ++j) k.S_per_s[static_cast<std::size_t>(j)] = 10.0 * std::pow(0.6, j);  // 10 .. 1e-3 /s
  const auto states = gr::solve_batch(k, gr::feed_fractions(ore, c), {0, 0.1, 1, 10, 100, 1000, 1e4});
  for (const auto& s : states) {
    const double sum = std::accumulate(s.mass_fraction.begin(), s.mass_fraction.end(), 0.0);
    EXPECT_NEAR(sum, 1.0, 1e-10) << "t = " << s.time_s;
  }
  EXPECT_GT(states.back().mass_fraction.back(), 0.5);  // it did grind
}

// Austin's normalised breakage with B(x, y) = (x/y)^alpha and S_j = a x_j^alpha (x measured at the class's lower
// bound, where B = 1) gives, for every class bound x_k, dR(x_k)/dt = -a x_k^alpha R(x_k): the mass coarser than
// x_k decays first-order at the rate of the class just above, exactly in the discrete form. So the production of
// fines (R ~ 1) is zero-order, P(x, t) - P(x, 0) = a x^alpha t, at early times (Austin, Klimpel & Luckie 1984).
TEST(GrindingPbm, AustinNormalisedBreakageMakesFinesAtAConstantRate) {
  gr::Ore ore;
  ore.appearance = {gr::Appearance::Family::austin, 4.0, 1.0, 0.9};  // phi = 1: B = (x/y)^0.9
  const double alpha = 0.9, a = 2.0 / std::pow(ore.top_size_m, alpha);
  const gr::SizeClasses c = gr::size_classes(ore);
  gr::BreakageKinetics k = empty_kinetics(c.size());
  for (int j = 0; j + 1 < c.size(); ++j) {
    k.S_per_s[static_cast<std::size_t>(j)] = a * std::pow(c.lower_m(j), alpha);
    const gr::ClassBreakage cb = gr::class_breakage(ore.appearance, c, j, 0);
    for (int i = j + 1; i < c.size(); ++i) k.b[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = cb.into[static_cast<std::size_t>(i)];
  }
  std::vector<double> m0(static_cast<std::size_t>(c.size()), 0.0);
  m0[0] = 1;  // a mono-size feed in the top class
  const std::vector<double> times = {0.002, 0.005, 0.01, 0.5, 2};
  const auto states = gr::solve_batch(k, m0, times);
  for (const auto& s : states)
    for (int kk = 1; kk < c.size(); ++kk) {
      const double x = c.upper_m[static_cast<std::size_t>(kk)];
      EXPECT_NEAR(gr::passing(c, s.mass_fraction, x), 1 - std::exp(-a * std::pow(x, alpha) * s.time_s), 1e-9)
          << "t = " << s.time_s << " s, x = " << x << " m";
    }
  // zero order: the fines finer than the 12th bound grow by the same amount per second in the first 10 ms
  const double x = c.upper_m[12], rate = a * std::pow(x, alpha);
  for (int q = 0; q < 3; ++q) EXPECT_NEAR(gr::passing(c, states[static_cast<std::size_t>(q)].mass_fraction, x) / times[static_cast<std::size_t>(q)], rate, 0.01 * rate);
  // and production_rate is that rate at the start
  EXPECT_NEAR(gr::production_rate(k, c, m0, x), rate, 1e-12 * rate);
}

// The t10 -> tn family t_n = 1 - (1 - t10)^((10/n)^beta), beta = 1, tabulated (computed by hand for this test) at
// the JK sizes n = 2, 4, 25, 50, 75; t_10 = t10 by construction.
TEST(GrindingAppearance, TheT10FamilyGivesItsTabulatedTn) {
  const gr::Appearance a;  // t10_rosin_rammler, beta = 1
  struct Row { double t10, t2, t4, t25, t50, t75; };
  const Row table[] = {{0.1, 0.40951, 0.231567, 0.041268, 0.020852, 0.01395},
                       {0.2, 0.67232, 0.427567, 0.08539, 0.043648, 0.029314},
                       {0.3, 0.83193, 0.590037, 0.13296, 0.06885, 0.046444},
                       {0.5, 0.96875, 0.823223, 0.242142, 0.129449, 0.088278}};
  for (const Row& r : table) {
    SCOPED_TRACE(r.t10);
    EXPECT_NEAR(gr::t_n(a, 10, r.t10), r.t10, 1e-12);
    EXPECT_NEAR(gr::t_n(a, 2, r.t10), r.t2, 1e-6);
    EXPECT_NEAR(gr::t_n(a, 4, r.t10), r.t4, 1e-6);
    EXPECT_NEAR(gr::t_n(a, 25, r.t10), r.t25, 1e-6);
    EXPECT_NEAR(gr::t_n(a, 50, r.t10), r.t50, 1e-6);
    EXPECT_NEAR(gr::t_n(a, 75, r.t10), r.t75, 1e-6);
  }
  // Ecs -> t10: A = 60 %, b = 0.667 t/kWh, Ecs = 1 kWh/t: 60 (1 - e^-0.667) = 29.205 %
  gr::Ore ore;
  EXPECT_NEAR(gr::t10_of(ore, 1.0), 0.29205239, 1e-7);
  EXPECT_EQ(gr::t10_of(ore, 0.0), 0.0);
  EXPECT_NEAR(gr::t10_of(ore, 1e6), 0.6, 1e-12);
}

// The class matrix of one event reproduces the family: the mass a parent of class j sends below each finer class
// bound x_k is P(x_k / D_j) of the family, D_j the class's representative size; the fractions sum to 1.
TEST(GrindingAppearance, ClassBreakageReproducesTheFamilyAtTheClassBounds) {
  gr::Ore ore;
  const gr::SizeClasses c = gr::size_classes(ore);
  for (double t10 : {1e-6, 0.05, 0.3}) {
    const int j = 3;
    const gr::ClassBreakage cb = gr::class_breakage(ore.appearance, c, j, t10);
    const double D = c.representative_m(j);
    EXPECT_NEAR(cb.broken, gr::progeny_passing(ore.appearance, c.lower_m(j) / D, t10), 1e-15);
    double sum = 0;
    for (int k = c.size() - 1; k > j; --k) {
      sum += cb.into[static_cast<std::size_t>(k)];
      EXPECT_NEAR(sum * cb.broken, gr::progeny_passing(ore.appearance, c.upper_m[static_cast<std::size_t>(k)] / D, t10), 1e-9 * cb.broken)
          << "t10 " << t10 << ", bound " << k;
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
  }
  // a weak event chips in proportion to its t10: f'(0) = (10 D_lower / D)^beta = 10 / 2^(1/4) for beta = 1
  EXPECT_NEAR(gr::class_breakage(ore.appearance, c, 2, 1e-7).broken / 1e-7, 10 / std::pow(2.0, 0.25), 1e-5);
}

// Capture: a 40 mm ball on a wall (R_eff = R = 20 mm) nips a 1 mm monolayer over r_c^2 = 2 R d = 4e-5 m^2; 60 % of
// that disc holds 0.6 x 4e-5 / (1e-6 / 4) = 96 particles of 2700 pi 1e-9 / 6 = 1.4137e-6 kg: 1.357e-4 kg. Ball on ball (R_eff = R/2) nips half. A particle as large as the ball is capped at r_c = R.
TEST(GrindingRates, CapturedMassFollowsTheMonolayerGeometry) {
  gr::Ore ore;
  gr::CaptureSetup s;
  s.ball_radius_m = 0.02;
  s.ore_mass_kg = 1;
  const double wall = gr::captured_mass_kg(ore, s, liftopt::dem::PairKind::ball_shell, 1e-3);
  EXPECT_NEAR(wall, 96 * 2700 * liftopt::core::pi * 1e-9 / 6, 1e-12);
  EXPECT_NEAR(gr::captured_mass_kg(ore, s, liftopt::dem::PairKind::ball_ball, 1e-3), wall / 2, 1e-15);
  EXPECT_NEAR(gr::captured_mass_kg(ore, s, liftopt::dem::PairKind::ball_shell, 0.02),
              0.6 * 0.02 * 0.02 * 4 / (0.02 * 0.02) * 2700 * liftopt::core::pi * 8e-6 / 6, 1e-12);
  ore.interstitial_filling = 0.5;  // a half-filled bed nips half
  EXPECT_NEAR(gr::captured_mass_kg(ore, s, liftopt::dem::PairKind::ball_shell, 1e-3), wall / 2, 1e-15);
}

// Rates from a synthetic spectrum: N collisions of energy E per second on the shell give S_j = N m_c f_j / M, f_j
// the fraction one event of Ecs = E / m_c breaks; doubling the collision count doubles S; a spectrum of weak
// collisions gives S proportional to the energy (the weak limit of the t10 relation).
TEST(GrindingRates, RateIsCollisionsTimesCapturedMassTimesBrokenFractionOverHoldUp) {
  gr::Ore ore;
  const gr::SizeClasses c = gr::size_classes(ore);
  gr::CaptureSetup s;
  s.ball_radius_m = 0.02;
  s.ore_mass_kg = 5;
  liftopt::dem::EnergyHistogram h;
  const int bin = 55;  // lo 1e-12 J, 5 per decade: centre 1e-12 x 10^(55.5/5) = 0.1259 J
  h.counts[1].assign(bin + 1, 0);
  h.counts[1][bin] = 2000;
  const double window = 4.0, E = 1e-12 * std::pow(10.0, 55.5 / 5);
  const gr::BreakageKinetics k = gr::breakage_kinetics(ore, c, s, h, window);
  for (int j : {0, 5, 12}) {
    const double mc = gr::captured_mass_kg(ore, s, liftopt::dem::PairKind::ball_shell, c.representative_m(j));
    const double f = gr::class_breakage(ore.appearance, c, j, gr::t10_of(ore, E / mc / 3600)).broken;
    EXPECT_NEAR(k.S_per_s[static_cast<std::size_t>(j)], 2000 / window * mc * f / 5, 1e-12) << "class " << j;
  }
  EXPECT_EQ(k.S_per_s.back(), 0.0);  // the pan
  h.counts[1][bin] = 4000;
  EXPECT_NEAR(gr::breakage_kinetics(ore, c, s, h, window).S_per_s[3], 2 * k.S_per_s[3], 1e-12);
  // weak collisions (1e-7 J): S proportional to E
  liftopt::dem::EnergyHistogram weak;
  weak.counts[0].assign(26, 0);
  weak.counts[0][25] = 1000;  // centre 10^(25.5/5 - 12) = 1.26e-7 J
  weak.counts[2].assign(31, 0);
  weak.counts[2][30] = 1000;  // 10x the energy
  liftopt::dem::EnergyHistogram only_first = weak;
  only_first.counts[2].clear();
  const double S_first = gr::breakage_kinetics(ore, c, s, only_first, 1).S_per_s[4];
  const double S_both = gr::breakage_kinetics(ore, c, s, weak, 1).S_per_s[4];
  // ball_ball nips half the mass but at twice the specific energy: same broken mass; 10x the energy: 10x more
  EXPECT_NEAR(S_both / S_first, 11.0, 0.01);
  // b stays a distribution for every breaking class
  for (int j = 0; j + 1 < c.size(); ++j) {
    double sum = 0;
    for (int i = j + 1; i < c.size(); ++i) sum += k.b[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
    EXPECT_NEAR(sum, 1.0, 1e-12) << "class " << j;
  }
}

// The grind of a feed: P80 falls with time, the time to the target is where the fraction finer than the target
// reaches 80 %, and the specific energy is P t / M.
TEST(GrindingGrind, TimeAndEnergyToTheTargetP80) {
  gr::Ore ore;
  const gr::SizeClasses c = gr::size_classes(ore);
  gr::BreakageKinetics k = family_kinetics(ore, c, 0.1, 0.0);
  for (int j = 0; j + 1 < c.size(); ++j) k.S_per_s[static_cast<std::size_t>(j)] = 0.05 * c.upper_m[static_cast<std::size_t>(j)] / ore.top_size_m;
  const gr::GrindResult g = gr::grind(ore, k, 10.0, 500.0);
  ASSERT_TRUE(std::isfinite(g.time_to_target_s));
  const auto at = gr::solve_batch(k, g.feed, {g.time_to_target_s});
  EXPECT_NEAR(gr::passing(c, at[0].mass_fraction, ore.target_P80_m), 0.8, 1e-6);
  EXPECT_NEAR(gr::size_passing(c, at[0].mass_fraction, 0.8), ore.target_P80_m, 1e-4 * ore.target_P80_m);
  EXPECT_NEAR(g.specific_energy_kWh_t, 500.0 * g.time_to_target_s / 10.0 / 3600, 1e-9);
  EXPECT_NEAR(g.P80_m.front(), ore.feed.F80_m, 0.02 * ore.feed.F80_m);  // the feed, read off its classes
  for (std::size_t i = 1; i < g.P80_m.size(); ++i) EXPECT_LT(g.P80_m[i], g.P80_m[i - 1]);
  EXPECT_GT(g.grinding_rate_t_h, 0);
  // no breakage: never reaches the target
  const gr::GrindResult none = gr::grind(ore, empty_kinetics(c.size()), 10.0, 500.0);
  EXPECT_TRUE(std::isnan(none.time_to_target_s));
  EXPECT_EQ(none.grinding_rate_t_h, 0.0);
}

// The feed forms both have 80 % passing at F80.
TEST(GrindingOre, FeedFormsPassEightyPercentAtF80) {
  gr::Feed f;
  f.F80_m = 1e-3, f.modulus = 0.8;
  EXPECT_NEAR(f.passing(1e-3), 0.8, 1e-12);
  f.form = gr::Feed::Form::gaudin_schuhmann;
  EXPECT_NEAR(f.passing(1e-3), 0.8, 1e-12);
  EXPECT_EQ(f.passing(1e-3 / std::pow(0.8, 1 / 0.8) * 1.01), 1.0);
  const gr::Ore ore;
  const auto m = gr::feed_fractions(ore, gr::size_classes(ore));
  EXPECT_NEAR(std::accumulate(m.begin(), m.end(), 0.0), 1.0, 1e-12);
  EXPECT_TRUE(gr::ore_problems(ore).empty());
}

// A window of three revolutions is a whole number of time steps, so it may fall short of 3 periods by part of a
// step (2.99999 revolutions in a lab-mill run): it still has three batches, each graded on its own spectra.
TEST(GrindingGrind, AWindowAHairShortOfWholeRevolutionsKeepsEveryBatch) {
  gr::Ore ore;
  gr::CaptureSetup s;
  s.ball_radius_m = 0.01;
  s.ore_mass_kg = 2;
  liftopt::dem::RunRecord run;
  run.mill_speed_rad_s = 7.0;
  run.measured_time_s = 3 * 2 * liftopt::core::pi / 7.0 * (1 - 2e-6);
  run.net_power_W = {10, 0.1, 3};
  run.collision_energy.counts[0].assign(51, 0);
  run.collision_energy.counts[0][50] = 3000;
  for (int b = 0; b < 3; ++b) {
    liftopt::dem::EnergyHistogram h;
    h.counts[0].assign(51, 0);
    h.counts[0][50] = 900 + 100 * b;
    run.collision_energy_by_batch.push_back(h);
  }
  const gr::GrindingFigures g = gr::grinding_figures(ore, s, run);
  ASSERT_EQ(g.S_per_s_by_batch.size(), 3u);
  EXPECT_LT(g.S_per_s_by_batch[0][0], g.S_per_s_by_batch[2][0]);
  EXPECT_TRUE(std::isfinite(g.specific_energy_kWh_t.stderr_));
}

// A continuous, perfectly mixed mill: one breaking class keeps f / (1 + S tau) of its feed (the batch's exp(-S t)
// averaged over the mill's exponential residence times), and two classes follow their own closed form.
TEST(GrindingContinuous, SteadyStateMatchesTheClosedFormsOfPerfectMixing) {
  const double S0 = 0.8, S1 = 0.15, f = 0.6, tau = 2.5;
  gr::BreakageKinetics k = empty_kinetics(3);
  k.S_per_s = {S0, S1, 0};
  k.b[1][0] = f, k.b[2][0] = 1 - f, k.b[2][1] = 1;
  const std::vector<double> m = gr::solve_continuous_steady(k, {0.7, 0.3, 0}, tau);
  const double m0 = 0.7 / (1 + S0 * tau);
  const double m1 = (0.3 + tau * f * S0 * m0) / (1 + S1 * tau);
  EXPECT_NEAR(m[0], m0, 1e-15);
  EXPECT_NEAR(m[1], m1, 1e-15);
  EXPECT_NEAR(m[0] + m[1] + m[2], 1.0, 1e-14);
}

// The dynamic form (CVODE) of a mill full of feed at t = 0 settles on the exact steady state, and its
// contents stay normalised on the way.
TEST(GrindingContinuous, TheDynamicMillSettlesOnTheSteadyState) {
  const gr::Ore ore;
  const gr::SizeClasses c = gr::size_classes(ore);
  const gr::BreakageKinetics k = family_kinetics(ore, c, 0.2, 0.01);
  const std::vector<double> feed = gr::feed_fractions(ore, c);
  const double tau = 300;
  const auto states = gr::solve_continuous(k, feed, feed, tau, {60, 600, 30 * tau});
  for (const auto& s : states) EXPECT_NEAR(std::accumulate(s.mass_fraction.begin(), s.mass_fraction.end(), 0.0), 1.0, 1e-10);
  const std::vector<double> steady = gr::solve_continuous_steady(k, feed, tau);
  for (std::size_t i = 0; i < steady.size(); ++i) EXPECT_NEAR(states.back().mass_fraction[i], steady[i], 1e-9) << "class " << i;
}

// The steady product is the batch product averaged over the exponential residence-time distribution,
// m(tau) = int_0^inf exp(-t/tau)/tau m_batch(t) dt: checked by quadrature of the CVODE batch solution.
TEST(GrindingContinuous, SteadyProductIsTheBatchProductOverExponentialResidenceTimes) {
  const gr::Ore ore;
  const gr::SizeClasses c = gr::size_classes(ore);
  const gr::BreakageKinetics k = family_kinetics(ore, c, 0.3, 0.004);
  const std::vector<double> feed = gr::feed_fractions(ore, c);
  const double tau = 200;
  // Gauss-Laguerre would do; the trapezoid in u = 1 - exp(-t/tau) with 4000 points is plenty for a smooth m_batch
  const int n = 4000;
  std::vector<double> times;
  for (int q = 1; q < n; ++q) times.push_back(-tau * std::log(1 - static_cast<double>(q) / n));
  const auto batch = gr::solve_batch(k, feed, times);
  std::vector<double> average(feed.size(), 0.0);
  for (std::size_t i = 0; i < feed.size(); ++i) {
    double sum = 0.5 * feed[i];  // u = 0: the feed; u = 1 (t = inf): the batch's end, the pan's share, weight 0.5
    for (const auto& s : batch) sum += s.mass_fraction[i];
    average[i] = sum / n;
  }
  const double pan_end = 1.0;  // everything ends in the pan
  average.back() += 0.5 * pan_end / n;
  const std::vector<double> steady = gr::solve_continuous_steady(k, feed, tau);
  for (std::size_t i = 0; i < steady.size(); ++i) EXPECT_NEAR(average[i], steady[i], 2e-4) << "class " << i;
}

// To the same P80 a perfectly mixed mill needs more mean residence time, so more energy per tonne, than a batch
// (plug-flow) grind: some ore leaves early and coarse while some stays and is overground.
TEST(GrindingContinuous, PerfectMixingNeedsMoreEnergyThanABatchToTheSameP80) {
  gr::Ore ore;
  const gr::SizeClasses c = gr::size_classes(ore);
  const gr::BreakageKinetics k = family_kinetics(ore, c, 0.2, 0.01);
  const gr::GrindResult batch = gr::grind(ore, k, 10.0, 500.0);
  ore.grind = gr::Ore::Grind::continuous;
  const gr::GrindResult mixed = gr::grind(ore, k, 10.0, 500.0);
  ASSERT_TRUE(std::isfinite(batch.time_to_target_s));
  ASSERT_TRUE(std::isfinite(mixed.time_to_target_s));
  EXPECT_GT(mixed.time_to_target_s, 1.2 * batch.time_to_target_s);
  EXPECT_GT(mixed.specific_energy_kWh_t, 1.2 * batch.specific_energy_kWh_t);
  // the residence time found is the one whose steady product has P80 = the target
  EXPECT_NEAR(gr::size_passing(c, gr::solve_continuous_steady(k, mixed.feed, mixed.time_to_target_s), 0.8), ore.target_P80_m,
              1e-6 * ore.target_P80_m);
  // capacity = hold-up / residence time, in t/h; specific energy = power / capacity
  EXPECT_NEAR(mixed.capacity_t_h, 10.0 / mixed.time_to_target_s * 3.6, 1e-12 * mixed.capacity_t_h);
  EXPECT_NEAR(mixed.specific_energy_kWh_t, 500.0 / 1e3 / mixed.capacity_t_h, 1e-9 * mixed.specific_energy_kWh_t);
  // fed at half the capacity the product is finer than the target
  ore.feed_rate_t_h = mixed.capacity_t_h / 2;
  const gr::GrindResult slow = gr::grind(ore, k, 10.0, 500.0);
  EXPECT_LT(slow.P80_at_feed_rate_m, ore.target_P80_m);
  EXPECT_TRUE(std::isnan(batch.capacity_t_h));
}

// The UFRJ model's fracture-energy distribution against hand values (objectives/grinding/ore.hpp): with e50 = 400
// J/kg and e_max = 10 e50 = 4000 J/kg, half the particles break where e* = e50, that is at e = e50 e_max / (e_max +
// e50) = 363.6 J/kg; at e* = e50 exp(sigma) the fraction is Phi(1) = 0.8413447; nothing breaks at no energy, all at
// and above e_max.
TEST(GrindingFractureEnergy, BrokenFractionIsHalfAtTheMedianAndOneAtTheTruncation) {
  gr::FractureEnergy f;  // e_inf 100 J/kg, d0 3 mm, phi 1, sigma 0.8, e_max = 10 e50
  const double d = 1e-3, e50 = 400, e_max = 4000;
  ASSERT_NEAR(f.median_J_kg(d), e50, 1e-12);
  EXPECT_NEAR(f.broken_fraction(e50 * e_max / (e_max + e50), d), 0.5, 1e-12);
  const double e_star = e50 * std::exp(f.sigma);
  EXPECT_NEAR(f.broken_fraction(e_star * e_max / (e_max + e_star), d), 0.8413447460685429, 1e-12);
  EXPECT_LT(f.broken_fraction(e50 * e_max / (e_max + e50), d), f.broken_fraction(e50, d));  // the truncation raises F below e_max
  EXPECT_EQ(f.broken_fraction(0, d), 0.0);
  EXPECT_LT(f.broken_fraction(1e-6, d), 1e-30);
  EXPECT_EQ(f.broken_fraction(e_max, d), 1.0);
  EXPECT_EQ(f.broken_fraction(5 * e_max, d), 1.0);
  EXPECT_GT(f.broken_fraction(0.999 * e_max, d), 0.999);
}

// e50(d) = e_inf [1 + (d0/d)^phi]: 100 (1 + 3/1) = 400 J/kg at 1 mm; with phi = 2 at 0.3 mm 100 (1 + 100) = 10100;
// coarse particles tend to e_inf; d0 = 0 removes the size effect.
TEST(GrindingFractureEnergy, MedianFollowsItsSizeLaw) {
  gr::FractureEnergy f;
  EXPECT_NEAR(f.median_J_kg(1e-3), 400, 1e-12);
  EXPECT_NEAR(f.median_J_kg(3e-3), 200, 1e-12);
  f.phi = 2;
  EXPECT_NEAR(f.median_J_kg(0.3e-3), 10100, 1e-9);
  EXPECT_NEAR(f.median_J_kg(10.0), 100, 1e-5);
  f.d0_m = 0;
  EXPECT_EQ(f.median_J_kg(1e-6), 100);
}

// Rates with the fracture-energy model from a synthetic spectrum: N collisions of energy E per second on the shell
// give S_j = N m_c F_j(E / m_c) f_j(t10) / M with Tavares' t10 = A (1 - exp(-b' e / e50_j)); a spectrum of weak
// collisions (1e-7 J), far below every class's fracture energy, breaks next to nothing (below 1e-15 of the t10
// model's S; the finest classes, whose captured mass is least, come nearest: 1e-19 measured).
TEST(GrindingFractureEnergy, RatesCountOnlyTheParticlesWeakerThanTheCollision) {
  gr::Ore ore;
  ore.breakage_probability = gr::Ore::BreakageProbability::fracture_energy;
  const gr::SizeClasses c = gr::size_classes(ore);
  gr::CaptureSetup s;
  s.ball_radius_m = 0.02;
  s.ore_mass_kg = 5;
  liftopt::dem::EnergyHistogram h;
  const int bin = 55;  // centre 1e-12 x 10^(55.5/5) = 0.1259 J
  h.counts[1].assign(bin + 1, 0);
  h.counts[1][bin] = 2000;
  const double window = 4.0, E = 1e-12 * std::pow(10.0, 55.5 / 5);
  const gr::BreakageKinetics k = gr::breakage_kinetics(ore, c, s, h, window);
  int partly = 0;
  for (int j = 0; j + 1 < c.size(); ++j) {
    const double d = c.representative_m(j);
    const double mc = gr::captured_mass_kg(ore, s, liftopt::dem::PairKind::ball_shell, d);
    const double e = E / mc, F = ore.fracture.broken_fraction(e, d);
    const double t10 = ore.A_percent / 100 * (1 - std::exp(-ore.fracture.b_prime * e / ore.fracture.median_J_kg(d)));
    const double f = gr::class_breakage(ore.appearance, c, j, t10).broken;
    EXPECT_NEAR(k.S_per_s[static_cast<std::size_t>(j)], 2000 / window * mc * F * f / 5, 1e-12) << "class " << j;
    if (F > 0.01 && F < 0.99) ++partly;
  }
  EXPECT_GT(partly, 2);  // the classes span the distribution, not only its tails
  liftopt::dem::EnergyHistogram weak;
  weak.counts[0].assign(26, 0);
  weak.counts[0][25] = 100000;  // centre 1.26e-7 J
  const gr::BreakageKinetics k_weak = gr::breakage_kinetics(ore, c, s, weak, 1);
  gr::Ore jk = ore;
  jk.breakage_probability = gr::Ore::BreakageProbability::t10;
  const gr::BreakageKinetics k_jk = gr::breakage_kinetics(jk, c, s, weak, 1);
  for (int j = 0; j + 1 < c.size(); ++j) {
    EXPECT_GT(k_jk.S_per_s[static_cast<std::size_t>(j)], 1e-9) << "class " << j;
    EXPECT_LT(k_weak.S_per_s[static_cast<std::size_t>(j)], 1e-15 * k_jk.S_per_s[static_cast<std::size_t>(j)]) << "class " << j;
  }
}

namespace {

using Role = gr::CaptureMaterial::Role;

/// Balls (material 0, 20 mm radius), ore media (material 1, 5 mm radius) and a liner (material 2), as capture_setup
/// gives a charge with ore media.
gr::CaptureSetup ore_media_setup() {
  gr::CaptureSetup s;
  s.ball_radius_m = 0.02;
  s.ore_mass_kg = 5;
  s.materials = {{"steel", Role::balls, 0.02}, {"ore", Role::ore, 0.005}, {"liner", Role::wall, 0}};
  return s;
}

/// A spectrum of `n` collisions in `bin` of kind q between materials a and b, in both splits.
void add_collisions(liftopt::dem::EnergyHistogram& h, liftopt::dem::PairKind q, int a, int b, int bin, std::uint64_t n) {
  const int nm = 3;
  if (h.material_count == 0) h.size_joint_split(nm);
  auto& kind = h.counts[static_cast<std::size_t>(q)];
  if (static_cast<int>(kind.size()) <= bin) kind.resize(static_cast<std::size_t>(bin + 1), 0);
  kind[static_cast<std::size_t>(bin)] += n;
  auto& joint = h.counts_by_kind_and_material_pair[static_cast<std::size_t>(q)][static_cast<std::size_t>(a * nm + b)];
  if (static_cast<int>(joint.size()) <= bin) joint.resize(static_cast<std::size_t>(bin + 1), 0);
  joint[static_cast<std::size_t>(bin)] += n;
}

}  // namespace

// Ore media: collisions of an ore particle with another, or with the liner, are no grinding-media nip and break
// nothing, however energetic (taken for ball nips, as before the split, they gave every class a rate).
TEST(GrindingRates, OnlyOreOreAndOreWallCollisionsBreakNothing) {
  gr::Ore ore;
  const gr::SizeClasses c = gr::size_classes(ore);
  const gr::CaptureSetup s = ore_media_setup();
  liftopt::dem::EnergyHistogram h;
  add_collisions(h, liftopt::dem::PairKind::ball_ball, 1, 1, 55, 2000);
  add_collisions(h, liftopt::dem::PairKind::ball_shell, 1, 2, 55, 2000);  // an ore particle (a) on the liner (b)
  add_collisions(h, liftopt::dem::PairKind::ball_lifter, 1, 2, 50, 500);
  const gr::BreakageKinetics k = gr::breakage_kinetics(ore, c, s, h, 4.0);
  for (int j = 0; j < c.size(); ++j) EXPECT_EQ(k.S_per_s[static_cast<std::size_t>(j)], 0.0) << "class " << j;
  const gr::CollisionUse use = gr::collision_use(s, h, 4.0);
  EXPECT_TRUE(use.by_material_pair);
  EXPECT_EQ(use.ball_nips_per_s, 0.0);
  EXPECT_EQ(use.ball_ore_per_s, 0.0);
  EXPECT_DOUBLE_EQ(use.skipped_per_s, 4500 / 4.0);
  // the same spectrum without the joint split (a stored run from before it): every collision a ball nip
  liftopt::dem::EnergyHistogram by_kind;
  by_kind.counts = h.counts;
  EXPECT_GT(gr::breakage_kinetics(ore, c, s, by_kind, 4.0).S_per_s[0], 0.0);
  // a steel ball on the liner still nips the bed with the charge's mean ball
  liftopt::dem::EnergyHistogram ball_wall = h;
  add_collisions(ball_wall, liftopt::dem::PairKind::ball_shell, 0, 2, 55, 2000);
  liftopt::dem::EnergyHistogram only_ball_wall;
  only_ball_wall.counts[1] = std::vector<std::uint64_t>(56, 0);
  only_ball_wall.counts[1][55] = 2000;
  gr::CaptureSetup no_materials = s;
  no_materials.materials.clear();
  EXPECT_EQ(gr::breakage_kinetics(ore, c, s, ball_wall, 4.0).S_per_s, gr::breakage_kinetics(ore, c, no_materials, only_ball_wall, 4.0).S_per_s);
}

// A ball (R_b = 20 mm) on an ore particle (R_o = 5 mm) nips the bed between two unequal spheres: R_eff = R_b R_o /
// (R_b + R_o) = 4 mm, so a 1 mm monolayer over r_c^2 = 2 R_eff d = 8e-6 m^2 holds 0.6 x 8e-6 / (1e-6 / 4) = 19.2
// particles of 2700 pi 1e-9 / 6 kg; for a coarse particle the disc is capped at the smaller sphere, r_c = R_o.
// The rate from ball-ore collisions alone is N m_c f / M with that m_c, not the mean ball's ball-ball m_c.
TEST(GrindingRates, ABallOnAnOreParticleNipsWithTheReducedRadiusOfTheTwo) {
  gr::Ore ore;
  const double particle = 2700 * liftopt::core::pi * 1e-9 / 6;
  EXPECT_NEAR(gr::captured_mass_ball_ore_kg(ore, 0.02, 0.005, 1e-3), 19.2 * particle, 1e-15);
  // d = 8 mm: 2 R_eff d = 6.4e-5 m^2 > R_o^2 = 2.5e-5 m^2: r_c = R_o
  EXPECT_NEAR(gr::captured_mass_ball_ore_kg(ore, 0.02, 0.005, 8e-3), 2.0 / 3 * liftopt::core::pi * 0.6 * 2700 * 8e-3 * 2.5e-5, 1e-15);
  // symmetric in the two radii, and a 40 mm ball on a 40 mm ball is the ball-ball nip
  EXPECT_DOUBLE_EQ(gr::captured_mass_ball_ore_kg(ore, 0.005, 0.02, 1e-3), gr::captured_mass_ball_ore_kg(ore, 0.02, 0.005, 1e-3));
  gr::CaptureSetup same;
  same.ball_radius_m = 0.02;
  EXPECT_NEAR(gr::captured_mass_ball_ore_kg(ore, 0.02, 0.02, 1e-3), gr::captured_mass_kg(ore, same, liftopt::dem::PairKind::ball_ball, 1e-3), 1e-15);

  const gr::SizeClasses c = gr::size_classes(ore);
  const gr::CaptureSetup s = ore_media_setup();
  liftopt::dem::EnergyHistogram h;
  add_collisions(h, liftopt::dem::PairKind::ball_ball, 0, 1, 55, 2000);  // steel (0) on ore (1)
  const double window = 4.0, E = 1e-12 * std::pow(10.0, 55.5 / 5);
  const gr::BreakageKinetics k = gr::breakage_kinetics(ore, c, s, h, window);
  for (int j : {0, 5, 12}) {
    const double d = c.representative_m(j);
    const double R_eff = 0.02 * 0.005 / 0.025;
    const double mc = 2.0 / 3 * liftopt::core::pi * ore.monolayer_packing * ore.density_kg_m3 * d * std::min(2 * R_eff * d, 0.005 * 0.005);
    const double f = gr::class_breakage(ore.appearance, c, j, gr::t10_of(ore, E / mc / 3600)).broken;
    EXPECT_NEAR(k.S_per_s[static_cast<std::size_t>(j)], 2000 / window * mc * f / 5, 1e-9 * k.S_per_s[static_cast<std::size_t>(j)]) << "class " << j;
    const double mc_mean_ball = gr::captured_mass_kg(ore, s, liftopt::dem::PairKind::ball_ball, d);
    EXPECT_GT(std::abs(mc - mc_mean_ball), 0.1 * mc) << "the test tells the two captures apart, class " << j;
  }
  EXPECT_DOUBLE_EQ(gr::collision_use(s, h, window).ball_ore_per_s, 2000 / window);
}

// Without ore media the joint split changes nothing, bit for bit: a spectrum split by material pair between two
// ball materials and a liner gives the S_i and b_ij of the same collisions split by kind alone.
TEST(GrindingRates, WithoutOreMediaTheMaterialPairSplitGivesTheSameRatesBitForBit) {
  gr::Ore ore;
  const gr::SizeClasses c = gr::size_classes(ore);
  gr::CaptureSetup s = ore_media_setup();
  s.materials[1].role = Role::balls;  // two ball materials
  liftopt::dem::EnergyHistogram h;
  add_collisions(h, liftopt::dem::PairKind::ball_ball, 0, 1, 40, 700);
  add_collisions(h, liftopt::dem::PairKind::ball_ball, 1, 1, 45, 300);
  add_collisions(h, liftopt::dem::PairKind::ball_ball, 0, 0, 52, 90);
  add_collisions(h, liftopt::dem::PairKind::ball_shell, 1, 2, 48, 400);
  add_collisions(h, liftopt::dem::PairKind::ball_lifter, 0, 2, 55, 50);
  liftopt::dem::EnergyHistogram by_kind;
  by_kind.counts = h.counts;
  gr::CaptureSetup plain = s;
  plain.materials.clear();
  const gr::BreakageKinetics split = gr::breakage_kinetics(ore, c, s, h, 3.0), old = gr::breakage_kinetics(ore, c, plain, by_kind, 3.0);
  EXPECT_EQ(split.S_per_s, old.S_per_s);
  EXPECT_EQ(split.b, old.b);
  EXPECT_FALSE(gr::collision_use(s, h, 3.0).by_material_pair);
  // with the second material ore the same spectrum gives other rates: the test can tell
  s.materials[1].role = Role::ore;
  EXPECT_NE(gr::breakage_kinetics(ore, c, s, h, 3.0).S_per_s, old.S_per_s);
}
