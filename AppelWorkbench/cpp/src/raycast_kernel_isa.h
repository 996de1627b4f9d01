// What raycast_kernel.h needs before it is compiled for one instruction set (raycast_kernel_sse2.cpp,
// raycast_kernel_avx2.cpp): the headers and the traversal's constants.
#pragma once

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

#include "appel/lightgrid.h"
#include "appel/predicates.h"
#include "appel/raycast.h"

namespace appel {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxStack = 256;

}  // namespace
}  // namespace appel

#pragma GCC diagnostic ignored "-Wpsabi"  // 32-byte vectors stay inside the always-inlined kernels
