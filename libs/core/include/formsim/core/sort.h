// formsim core: keeping an index order sorted as the keys drift.
#pragma once

#include <cstddef>
#include <vector>

namespace formsim {

/// Sorts `order` (indices) by key(index), ascending, by insertion: O(n)
/// when the order is already nearly sorted, as a sweep along x is from one
/// step to the next (robots barely move), and stable.
template <class Key>
void insertionSortBy(std::vector<std::size_t>& order, Key key) {
  for (std::size_t i = 1; i < order.size(); ++i) {
    const std::size_t v = order[i];
    const auto kv = key(v);
    std::size_t j = i;
    while (j > 0 && key(order[j - 1]) > kv) {
      order[j] = order[j - 1];
      --j;
    }
    order[j] = v;
  }
}

}  // namespace formsim
