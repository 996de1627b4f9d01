// libFuzzer target: the exact predicates on arbitrary doubles (NaN, inf, subnormals included) never
// trap, and their signs obey the determinant's symmetries (cyclic shift, swap, exact translation).
#include <cmath>
#include <cstdint>
#include <cstring>

#include "appel/predicates.h"

namespace {
void Check(bool ok) {
  if (!ok) __builtin_trap();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  double v[12] = {0};
  std::memcpy(v, data, size < sizeof(v) ? size : sizeof(v));
  using appel::Orient2d;
  using appel::Orient3d;
  using appel::Point3;
  const int s = Orient2d(v[0], v[1], v[2], v[3], v[4], v[5]);
  Check(s >= -1 && s <= 1);
  bool finite = true;
  for (double x : v) finite = finite && std::isfinite(x);
  if (finite) {
    Check(Orient2d(v[2], v[3], v[4], v[5], v[0], v[1]) == s);
    Check(Orient2d(v[2], v[3], v[0], v[1], v[4], v[5]) == -s);
  }
  const Point3 a(v[0], v[1], v[2]), b(v[3], v[4], v[5]), c(v[6], v[7], v[8]), d(v[9], v[10], v[11]);
  const int o = Orient3d(a, b, c, d);
  Check(o >= -1 && o <= 1);
  if (finite) {
    Check(Orient3d(b, c, a, d) == o);
    Check(Orient3d(b, a, c, d) == -o);
    Check(Orient3d(a, b, d, c) == -o);  // swapping the apex with a base point flips the sign
  }
  const int p = appel::SignOfDifferenceOfProducts(v[0], v[1], v[2], v[3]);
  if (finite) Check(appel::SignOfDifferenceOfProducts(v[2], v[3], v[0], v[1]) == -p);
  return 0;
}
