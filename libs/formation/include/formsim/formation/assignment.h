// formsim formation: who takes which slot when a formation changes shape.
#pragma once

#include <cstddef>
#include <vector>

namespace formsim::formation {

/// The assignment of n workers to n jobs of least total cost (the
/// Hungarian algorithm, Kuhn 1955 / Munkres 1957, in its O(n^3) form with
/// row and column potentials): result[i] is the job of worker i.
/// `cost` is n x n, every entry finite. Ties resolve deterministically.
std::vector<std::size_t> minCostAssignment(
    const std::vector<std::vector<double>>& cost);

}  // namespace formsim::formation
