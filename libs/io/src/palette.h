// Private: one colour per robot, shared by the plots and the 3-D scene.
#pragma once

#include <cstddef>

namespace formsim::io::detail {

/// "#rrggbb" for robot i: black for the leader (0), then the ten tab10
/// colours for the followers, cycling.
inline const char* robotColourHex(std::size_t i) {
  static const char* kColours[] = {"#000000", "#d62728", "#2ca02c", "#1f77b4",
                                   "#ff7f0e", "#9467bd", "#8c564b", "#e377c2",
                                   "#17becf", "#bcbd22", "#7f7f7f"};
  return i == 0 ? kColours[0] : kColours[1 + (i - 1) % 10];
}

}  // namespace formsim::io::detail
