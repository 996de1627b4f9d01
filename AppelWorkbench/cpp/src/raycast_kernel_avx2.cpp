// The ray kernels for AVX2 (chosen at run time where the CPU has it): the same source as the SSE2 copy
// in raycast_kernel_sse2.cpp, compiled with the target attribute and the AVX2-only blends.
#include "raycast_kernel_isa.h"

#define APPEL_RAY_ISA avx2
#define APPEL_RAY_TARGET __attribute__((target("avx2")))
#define APPEL_RAY_AVX2
#include "raycast_entry.h"
#include "raycast_kernel.h"
#include "raycast_lightgrid.h"
