// The slot assignment: least total cost, checked against every permutation.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "formsim/formation/assignment.h"

namespace formsim::formation {
namespace {

double total(const std::vector<std::vector<double>>& c,
             const std::vector<std::size_t>& a) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += c[i][a[i]];
  return s;
}

TEST(Assignment, OptimalOnRandomSmallCases) {
  std::mt19937 g(5);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  for (std::size_t n = 1; n <= 7; ++n)
    for (int rep = 0; rep < 30; ++rep) {
      std::vector<std::vector<double>> c(n, std::vector<double>(n));
      for (auto& row : c)
        for (auto& x : row) x = u(g);
      const auto a = minCostAssignment(c);
      // A permutation...
      std::vector<std::size_t> sorted = a;
      std::sort(sorted.begin(), sorted.end());
      for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(sorted[i], i);
      // ... and none is cheaper.
      std::vector<std::size_t> perm(n);
      std::iota(perm.begin(), perm.end(), 0);
      double best = 1e300;
      do best = std::min(best, total(c, perm));
      while (std::next_permutation(perm.begin(), perm.end()));
      EXPECT_NEAR(total(c, a), best, 1e-9) << "n = " << n;
    }
}

TEST(Assignment, CrossingSlotsAreSwapped) {
  // Two followers whose new slots are each other's: the assignment swaps
  // them rather than crossing.
  const std::vector<std::vector<double>> c{{2.0, 0.1}, {0.1, 2.0}};
  EXPECT_EQ(minCostAssignment(c), (std::vector<std::size_t>{1, 0}));
  EXPECT_TRUE(minCostAssignment({}).empty());
  EXPECT_THROW(minCostAssignment({{1.0, 2.0}}), std::invalid_argument);
}

}  // namespace
}  // namespace formsim::formation
