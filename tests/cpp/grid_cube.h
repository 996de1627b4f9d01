// Test mesh shared by the ray-engine tests: a closed cube whose sides are grids of integer vertices.
#pragma once
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "appel/raycast.h"

namespace appel {

/// A closed cube [0,n]^3 with each face an n x n grid of integer vertices, two triangles per cell
/// with alternating diagonals; outward orientation; one face id per cube side.
struct GridCube {
  std::vector<double> v;
  std::vector<int32_t> t, f;
  int n;
  explicit GridCube(int n_) : n(n_) {
    for (int side = 0; side < 6; ++side) {
      const int axis = side / 2;
      const bool hi = side % 2;
      const int base = static_cast<int>(v.size() / 3);
      for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
          double p[3];
          p[axis] = hi ? n : 0;
          p[(axis + 1) % 3] = i;
          p[(axis + 2) % 3] = j;
          v.insert(v.end(), {p[0], p[1], p[2]});
        }
      auto id = [&](int i, int j) { return base + i * (n + 1) + j; };
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
          // (axis+1, axis+2) is right-handed with axis: counter-clockwise seen from +axis.
          if ((i + j) % 2) {
            if (hi) t.insert(t.end(), {a, b, c, a, c, d}); else t.insert(t.end(), {a, c, b, a, d, c});
          } else {
            if (hi) t.insert(t.end(), {a, b, d, b, c, d}); else t.insert(t.end(), {a, d, b, b, d, c});
          }
          f.insert(f.end(), {side, side});
        }
    }
  }
  RayScene Scene() const {
    RayScene s;
    EXPECT_EQ(s.Build(v.data(), v.size() / 3, t.data(), f.data(), t.size() / 3), Status::Ok);
    return s;
  }
};

}  // namespace appel
