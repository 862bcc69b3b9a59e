#include <gtest/gtest.h>

#include "contact/contact_law.hpp"

TEST(Build, HertzOnlyHistoryIsEmpty) {
  using L = dem::ContactLaw<dem::NormalHertz, dem::TangentialOff>;
  EXPECT_EQ(sizeof(L::History), 1u);
}
