#include <gtest/gtest.h>

#include "aquaev/frontend/disparity_prior.hpp"

namespace aquaev::frontend {
namespace {

TEST(FrontendPrior, EmptyHasNoPrior) {
  DisparityPrior p;
  EXPECT_FALSE(p.prior(3).has_value());
  EXPECT_FALSE(p.median().has_value());
}

TEST(FrontendPrior, OwnDisparityFirstThenMedian) {  // Eq. 18
  DisparityPrior p;
  p.update({1, 2, 3}, {{10.F, 1.F}, {20.F, -1.F}, {50.F, 0.F}});
  ASSERT_TRUE(p.prior(2).has_value());
  EXPECT_FLOAT_EQ(p.prior(2)->x(), 20.F);
  EXPECT_FLOAT_EQ(p.prior(2)->y(), -1.F);
  // Unknown id: component-wise median of the previous frame.
  ASSERT_TRUE(p.prior(99).has_value());
  EXPECT_FLOAT_EQ(p.prior(99)->x(), 20.F);
  EXPECT_FLOAT_EQ(p.prior(99)->y(), 0.F);
  EXPECT_FALSE(p.own(99).has_value());
}

TEST(FrontendPrior, MedianIsRobustAndEvenSizesAverage) {
  DisparityPrior p;
  p.update({1, 2, 3, 4}, {{10.F, 0.F}, {12.F, 2.F}, {14.F, 4.F}, {900.F, 6.F}});
  ASSERT_TRUE(p.median().has_value());
  EXPECT_FLOAT_EQ(p.median()->x(), 13.F);  // the outlier 900 does not move it
  EXPECT_FLOAT_EQ(p.median()->y(), 3.F);
}

TEST(FrontendPrior, OnlyThePreviousFrameCounts) {
  DisparityPrior p;
  p.update({1, 2}, {{10.F, 0.F}, {30.F, 0.F}});
  p.update({2, 3}, {{40.F, 0.F}, {44.F, 0.F}});
  EXPECT_FALSE(p.own(1).has_value());  // id 1 was not matched in the last frame
  EXPECT_FLOAT_EQ(p.prior(1)->x(), 42.F);
  EXPECT_FLOAT_EQ(p.prior(2)->x(), 40.F);
}

TEST(FrontendPrior, EmptyFrameKeepsMedianButDropsIds) {
  DisparityPrior p;
  p.update({1, 2, 3}, {{10.F, 0.F}, {20.F, 0.F}, {30.F, 0.F}});
  p.update({}, {});
  EXPECT_FALSE(p.own(1).has_value());
  ASSERT_TRUE(p.median().has_value());
  EXPECT_FLOAT_EQ(p.median()->x(), 20.F);
  p.reset();
  EXPECT_FALSE(p.median().has_value());
}

}  // namespace
}  // namespace aquaev::frontend
