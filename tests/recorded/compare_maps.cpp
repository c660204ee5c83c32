// compare_maps A.bt B.bt [MAX_DIFFERENT_FRACTION]: whether two maps hold the same cells.
// Prints the cells with p > 0.5 of each, how many are in one only or differ in p by more than
// 1e-3, and exits 1 when those exceed the fraction (default 0: identical) of A's cells.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <tuple>

#include "pretouch/map/occupancy_map.hpp"

using namespace pretouch;

namespace {
using Key = std::tuple<long, long, long>;
std::map<Key, double> cellsOf(const OccupancyMap& m) {
  std::map<Key, double> out;
  const double r = m.resolution();
  for (const auto& p : m.probabilisticCloud(0.5 + 1e-9).points)
    out[{std::lround(p.position_m.x() / r - 0.5), std::lround(p.position_m.y() / r - 0.5),
         std::lround(p.position_m.z() / r - 0.5)}] = p.p;
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: compare_maps A.bt B.bt [MAX_DIFFERENT_FRACTION]\n");
    return 2;
  }
  try {
    const auto a = cellsOf(OccupancyMap::load(argv[1]));
    const auto b = cellsOf(OccupancyMap::load(argv[2]));
    const double max_fraction = argc > 3 ? std::atof(argv[3]) : 0.0;
    std::size_t only_a = 0, only_b = 0, differ = 0;
    for (const auto& [k, p] : a) {
      const auto it = b.find(k);
      if (it == b.end())
        ++only_a;
      else if (std::abs(it->second - p) > 1e-3)
        ++differ;
    }
    for (const auto& [k, p] : b) only_b += a.count(k) ? 0 : 1;
    const std::size_t bad = only_a + only_b + differ;
    std::printf(
        "cells p > 0.5: %zu and %zu; %zu only in the first, %zu only in the second, %zu "
        "differ in p; %.5f of the first's cells\n",
        a.size(), b.size(), only_a, only_b, differ, a.empty() ? 0.0 : double(bad) / a.size());
    return a.empty() || double(bad) > max_fraction * double(a.size()) ? 1 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "compare_maps: %s\n", e.what());
    return 2;
  }
}
