// fold_plan.hpp: the per-fold neighbourhood plan's pure functions.
#include <gtest/gtest.h>

#include "flexarm/fw/fold_plan.hpp"

namespace fw = flexarm::fw;

namespace {

using D = double;

fw::FoldPlan<D> plan_of(std::initializer_list<double> gains) {
  fw::FoldPlan<D> p{};
  std::size_t i = 0;
  for (double c : gains) p.anticipation[i++] = fw::Ratio_1<D>(c);
  p.folds = static_cast<std::uint32_t>(gains.size() - 1);
  return p;
}

}  // namespace

TEST(FoldPlan, WithoutAPlanEntryFollowsMaxEntries) {
  const fw::FoldPlan<D> none{};
  EXPECT_FALSE(fw::fold_plan_active(none));
  // det A rising or falling does not matter without a plan: only the entry count.
  EXPECT_TRUE(fw::fold_entry_allowed<D>(none, 0, fw::Count_1<D>(1), fw::DetA_kgm3<D>(2e-5), fw::DetA_kgm3<D>(1e-5)));
  EXPECT_FALSE(fw::fold_entry_allowed<D>(none, 1, fw::Count_1<D>(1), fw::DetA_kgm3<D>(1e-5), fw::DetA_kgm3<D>(2e-5)));
  EXPECT_TRUE(fw::fold_entry_allowed<D>(none, 1, fw::Count_1<D>(2), fw::DetA_kgm3<D>(1e-5), fw::DetA_kgm3<D>(2e-5)));
}

TEST(FoldPlan, WithAPlanOneEntryPerFoldAndOnlyWhileDetAFalls) {
  const fw::FoldPlan<D> p = plan_of({0.3, 0.5, 0.0});  // two folds
  ASSERT_TRUE(fw::fold_plan_active(p));
  const fw::Count_1<D> one(1);  // max_entries is ignored under a plan
  EXPECT_TRUE(fw::fold_entry_allowed<D>(p, 0, one, fw::DetA_kgm3<D>(1e-5), fw::DetA_kgm3<D>(2e-5)));
  EXPECT_TRUE(fw::fold_entry_allowed<D>(p, 1, one, fw::DetA_kgm3<D>(-1e-5), fw::DetA_kgm3<D>(-2e-5)));
  EXPECT_FALSE(fw::fold_entry_allowed<D>(p, 2, one, fw::DetA_kgm3<D>(1e-5), fw::DetA_kgm3<D>(2e-5)));
  // Just after an exit |det A| grows: no re-entry.
  EXPECT_FALSE(fw::fold_entry_allowed<D>(p, 1, one, fw::DetA_kgm3<D>(-3.4e-5), fw::DetA_kgm3<D>(-3.3e-5)));
  EXPECT_FALSE(fw::fold_entry_allowed<D>(p, 1, one, fw::DetA_kgm3<D>(1e-5), fw::DetA_kgm3<D>(1e-5)));
}

TEST(FoldPlan, AnticipationGainPerSegment) {
  const fw::FoldPlan<D> p = plan_of({0.3, 0.5, 0.1});
  const fw::Ratio_1<D> dflt(0.7);
  EXPECT_EQ(fw::fold_anticipation_gain<D>(fw::FoldPlan<D>{}, 3, dflt), 0.7);
  EXPECT_EQ(fw::fold_anticipation_gain<D>(p, 0, dflt), 0.3);
  EXPECT_EQ(fw::fold_anticipation_gain<D>(p, 1, dflt), 0.5);
  EXPECT_EQ(fw::fold_anticipation_gain<D>(p, 2, dflt), 0.1);  // after the last fold
  EXPECT_EQ(fw::fold_anticipation_gain<D>(p, 7, dflt), 0.1);
}

TEST(FoldPlan, SpeedReferenceIsContinuousAtTheExitAndEndsOnTheTarget) {
  using CS = fw::ComSpeed_m_s<D>;
  using TA = fw::TipAccel_m_s2<D>;
  fw::SpeedRamp<D> blend{};
  bool pending = false;
  CS v(0);
  TA a(0);
  const fw::Ratio_1<D> g(0.1);  // c_k gamma
  const fw::TipVelocity_m_s<D> vx(-0.02);
  const TA ax(0.01);
  // Before any exit: the target alone.
  fw::fold_speed_reference<D>(blend, pending, g, vx, ax, CS(-1e-3), fw::Time_s<D>(1.0), fw::Time_s<D>(1.5), v, a);
  EXPECT_DOUBLE_EQ(v, -2e-3);
  EXPECT_DOUBLE_EQ(a, 1e-3);
  // At the exit: the reference starts at the measured CoM speed ...
  pending = true;
  fw::fold_speed_reference<D>(blend, pending, g, vx, ax, CS(-5e-3), fw::Time_s<D>(2.0), fw::Time_s<D>(1.5), v, a);
  EXPECT_FALSE(pending);
  EXPECT_NEAR(v, -5e-3, 1e-15);
  // ... and is back on the target once the blend has run out.
  fw::fold_speed_reference<D>(blend, pending, g, vx, ax, CS(0), fw::Time_s<D>(3.6), fw::Time_s<D>(1.5), v, a);
  EXPECT_NEAR(v, -2e-3, 1e-15);
  EXPECT_NEAR(a, 1e-3, 1e-15);
}
