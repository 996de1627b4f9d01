/* What this machine gives a second thread, measured beside the ray benchmark (bench_rays.py builds
 * and runs it). Two loops with no memory shared and nothing written but a register:
 *   fma: ten independent AVX2 multiply-add chains (compute-bound: the core's vector ports);
 *   l2:  sums over a private 1 MB array (each thread its own; bound by the core's L2).
 * Each runs on one thread, then on two at once; the ratio is 2 x (one-thread time) / (two-thread
 * time): 2.0 on two free cores, ~1 where the two virtual CPUs share one core's ports or the host
 * lowers the clock when both are busy. A program's 2-thread scaling can not beat the machine's.
 * Usage: two_threads [reps]. Prints one JSON object. */
#include <immintrin.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static int mode;

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + t.tv_nsec * 1e-9;
}

static void* work(void* out) {
  double s = 0;
  if (mode == 0) {
    __m256d a[10];
    const __m256d m = _mm256_set1_pd(0.999999), c = _mm256_set1_pd(1e-7);
    for (int k = 0; k < 10; k++) a[k] = _mm256_set1_pd(k + 1);
    for (long i = 0; i < 60000000; i++) {
#pragma GCC unroll 10
      for (int k = 0; k < 10; k++) a[k] = _mm256_fmadd_pd(a[k], m, c);
    }
    for (int k = 0; k < 10; k++) s += _mm256_cvtsd_f64(a[k]);
  } else {
    const size_t n = (1u << 20) / 8;
    double* x = aligned_alloc(64, n * 8);
    for (size_t i = 0; i < n; i++) x[i] = (double)i;
    __m256d s0 = _mm256_setzero_pd(), s1 = s0;
    for (int r = 0; r < 6000; r++)
      for (size_t i = 0; i < n; i += 8) {
        s0 = _mm256_add_pd(s0, _mm256_load_pd(x + i));
        s1 = _mm256_add_pd(s1, _mm256_load_pd(x + i + 4));
      }
    s = _mm256_cvtsd_f64(_mm256_add_pd(s0, s1));
    free(x);
  }
  *(double*)out = s;
  return 0;
}

static int cmp(const void* a, const void* b) {
  const double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

int main(int argc, char** argv) {
  const int reps = argc > 1 ? atoi(argv[1]) : 5;
  const char* names[2] = {"fma", "l2"};
  printf("{");
  for (mode = 0; mode < 2; mode++) {
    double ratio[64], one[64], two[64], sink[2];
    for (int r = 0; r < reps && r < 64; r++) {
      double t0 = now();
      work(&sink[0]);
      double t1 = now();
      pthread_t th;
      pthread_create(&th, 0, work, &sink[1]);
      work(&sink[0]);
      pthread_join(th, 0);
      double t2 = now();
      one[r] = t1 - t0;
      two[r] = t2 - t1;
      ratio[r] = 2 * one[r] / two[r];
    }
    qsort(ratio, reps, sizeof(double), cmp);
    qsort(one, reps, sizeof(double), cmp);
    qsort(two, reps, sizeof(double), cmp);
    printf("%s\"%s\": {\"ratio_median\": %.3f, \"ratio_min\": %.3f, \"ratio_max\": %.3f, \"one_thread_s_min\": %.4f, "
           "\"two_threads_s_min\": %.4f, \"ratio_of_minima\": %.3f}", mode ? ", " : "", names[mode], ratio[reps / 2],
           ratio[0], ratio[reps - 1], one[0], two[0], 2 * one[0] / two[0]);
  }
  printf("}\n");
  return 0;
}
