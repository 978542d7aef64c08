# hurdle_bench: one Google Benchmark executable, one *_bench.cpp per component.
# Debian's libbenchmark-dev ships a CMake package with benchmark::benchmark
# (and benchmark::benchmark_main, unused: support/main.cpp adds context).
find_package(benchmark REQUIRED)

file(GLOB HURDLE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
# The ODE step needs the ODE example's simulation library (examples/ode_quadruped).
set(HURDLE_BENCH_HAVE_ODE OFF)
set(hurdle_bench_ode_dir ${PROJECT_SOURCE_DIR}/examples/ode_quadruped)
if(TARGET hurdle_quadruped_sim AND EXISTS ${hurdle_bench_ode_dir}/quadruped/brain.hpp)
  set(HURDLE_BENCH_HAVE_ODE ON)
else()
  list(FILTER HURDLE_BENCH_SOURCES EXCLUDE REGEX "/ode_bench\\.cpp$")
  message(STATUS "hurdle_bench: no hurdle_quadruped_sim target with quadruped/brain.hpp (HURDLE_BUILD_EXAMPLES "
                 "off, ODE missing, or an older example); "
                 "the ODE step benchmark is left out")
endif()

add_executable(hurdle_bench ${HURDLE_BENCH_SOURCES} support/main.cpp support/alloc_counter.cpp)
target_include_directories(hurdle_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hurdle_bench PRIVATE hurdle::hurdle hurdle_warnings benchmark::benchmark)
if(HURDLE_BENCH_HAVE_ODE)
  target_link_libraries(hurdle_bench PRIVATE hurdle_quadruped_sim)
endif()

# Opt-in: the benchmarks (not the library target) for this machine's
# instruction set, to compare an update against the peak it could reach.
option(HURDLE_BENCH_NATIVE "Compile the benchmarks with -march=native" OFF)
if(HURDLE_BENCH_NATIVE)
  # GCC 12's AVX-512 headers (_mm512_undefined_pd's self-initialised __Y)
  # trip -Wmaybe-uninitialized in every Eigen packet op: ~1000 false alarms.
  target_compile_options(hurdle_bench PRIVATE -march=native -Wno-maybe-uninitialized)
endif()

# Recorded in the JSON context so a result file says how it was built.
string(TOUPPER "${CMAKE_BUILD_TYPE}" hurdle_bench_bt)
set(hurdle_bench_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${hurdle_bench_bt}}")
if(HURDLE_BENCH_NATIVE)
  string(APPEND hurdle_bench_flags " -march=native")
endif()
string(STRIP "${hurdle_bench_flags}" hurdle_bench_flags)
target_compile_definitions(hurdle_bench PRIVATE
  "HURDLE_BENCH_BUILD=\"${CMAKE_BUILD_TYPE}: ${hurdle_bench_flags}\"")

# hurdle_tail: the tick's latency distribution, one sealed child process per
# case (tail/tail_latency.cpp); its own executable because each case forks.
add_executable(hurdle_tail tail/tail_latency.cpp support/alloc_counter.cpp)
target_include_directories(hurdle_tail PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hurdle_tail PRIVATE hurdle::hurdle hurdle_warnings)
target_compile_definitions(hurdle_tail PRIVATE
  "HURDLE_BENCH_BUILD=\"${CMAKE_BUILD_TYPE}: ${hurdle_bench_flags}\"")

# hurdle_detection_quality: detection against ground truth on synthetic
# strides (quality/detection_quality.cpp); not a timing, so no Google Benchmark.
add_executable(hurdle_detection_quality quality/detection_quality.cpp)
target_link_libraries(hurdle_detection_quality PRIVATE hurdle::hurdle hurdle_warnings)
