// SPDX-License-Identifier: MIT
/// @file
/// Probes of the core itself: its clock (a chain of dependent integer adds, one per
/// cycle) and its floating-point peak for each instruction set (independent FMA chains).
#include <benchmark/benchmark.h>

#include <immintrin.h>

#include <cstdint>

namespace hurdle_bench {
namespace {

/// 1000 dependent adds per iteration: one cycle each on any x86 core.
void machine_clock(benchmark::State& state) {
  for (auto _ : state) {
    std::uint64_t x = 0;
    asm volatile(".rept 1000\n\taddq $1, %0\n\t.endr" : "+r"(x));
    benchmark::DoNotOptimize(x);
  }
  state.counters["Hz"] = benchmark::Counter(1000, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(machine_clock);

// Independent chains: at least latency x pipes (Zen 5: FMA 4 x 2, FMUL 3 x 2,
// FADD 2 x 2) so the FP units never wait, and few enough to stay in registers
// (32 zmm; 16 ymm/xmm without AVX-512 encoding).
constexpr int kChains = 16;
constexpr int kChains256 = 12;
constexpr int kChainsSse = 6;
constexpr int kInner = 256;

// GCC 12's own avx512fintrin.h trips -Wuninitialized in _mm512_reduce_add_pd.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
__attribute__((target("avx512f,fma"))) double fma_avx512(int reps) {
  __m512d acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = _mm512_set1_pd(1.0 + 1e-3 * i);
  __m512d b = _mm512_set1_pd(0.999999), c = _mm512_set1_pd(1e-7);
  asm("" : "+v"(b), "+v"(c));  // opaque: no constant folding of the chains
  for (int r = 0; r < reps; ++r) {
    asm volatile("" : "+v"(b));  // keeps the call from being hoisted out of the timed loop
#pragma GCC unroll 16  // -O2 does not unroll: acc[] would live in memory
    for (int i = 0; i < kChains; ++i) acc[i] = _mm512_fmadd_pd(acc[i], b, c);
  }
  __m512d s = acc[0];
  for (int i = 1; i < kChains; ++i) s = _mm512_add_pd(s, acc[i]);
  return _mm512_reduce_add_pd(s);
}
#pragma GCC diagnostic pop

__attribute__((target("avx2,fma"))) double fma_avx2(int reps) {
  __m256d acc[kChains256];
  for (int i = 0; i < kChains256; ++i) acc[i] = _mm256_set1_pd(1.0 + 1e-3 * i);
  __m256d b = _mm256_set1_pd(0.999999), c = _mm256_set1_pd(1e-7);
  asm("" : "+x"(b), "+x"(c));
  for (int r = 0; r < reps; ++r) {
    asm volatile("" : "+x"(b));
#pragma GCC unroll 16
    for (int i = 0; i < kChains256; ++i) acc[i] = _mm256_fmadd_pd(acc[i], b, c);
  }
  __m256d s = acc[0];
  for (int i = 1; i < kChains256; ++i) s = _mm256_add_pd(s, acc[i]);
  double out[4];
  _mm256_storeu_pd(out, s);
  return out[0] + out[1] + out[2] + out[3];
}

/// SSE2, the x86-64 baseline the library is built for without -march: no FMA,
/// so separate multiply and add chains (both pipes pairs busy).
double mul_add_sse2(int reps) {
  __m128d m[kChainsSse], a[kChainsSse];
  for (int i = 0; i < kChainsSse; ++i) {
    m[i] = _mm_set1_pd(1.0 + 1e-3 * i);
    a[i] = _mm_set1_pd(1.0 - 1e-3 * i);
  }
  __m128d b = _mm_set1_pd(0.999999), c = _mm_set1_pd(1e-7);
  asm("" : "+x"(b), "+x"(c));
  for (int r = 0; r < reps; ++r) {
    asm volatile("" : "+x"(b));
#pragma GCC unroll 16
    for (int i = 0; i < kChainsSse; ++i) {
      m[i] = _mm_mul_pd(m[i], b);
      a[i] = _mm_add_pd(a[i], c);
    }
  }
  __m128d s = _mm_setzero_pd();
  for (int i = 0; i < kChainsSse; ++i) s = _mm_add_pd(s, _mm_add_pd(m[i], a[i]));
  double out[2];
  _mm_storeu_pd(out, s);
  return out[0] + out[1];
}

void machine_peak_avx512_fma(benchmark::State& state) {
  if (!__builtin_cpu_supports("avx512f")) {
    state.SkipWithError("no AVX-512F");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(fma_avx512(kInner));
  state.counters["FLOPS"] =
      benchmark::Counter(double{kInner} * kChains * 8 * 2, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(machine_peak_avx512_fma);

void machine_peak_avx2_fma(benchmark::State& state) {
  if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) {
    state.SkipWithError("no AVX2/FMA");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(fma_avx2(kInner));
  state.counters["FLOPS"] =
      benchmark::Counter(double{kInner} * kChains256 * 4 * 2, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(machine_peak_avx2_fma);

void machine_peak_sse2(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(mul_add_sse2(kInner));
  state.counters["FLOPS"] =
      benchmark::Counter(double{kInner} * kChainsSse * 2 * 2, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(machine_peak_sse2);

}  // namespace
}  // namespace hurdle_bench
