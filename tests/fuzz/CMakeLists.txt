# libFuzzer harnesses (README.md): the controller and the state-file loader;
# the layers called directly (detection stage, predictors, map).
# Added by tests/CMakeLists.txt only with HURDLE_BUILD_FUZZERS=ON and clang.
foreach(harness controller layers)
  set(target hurdle_fuzz_${harness})
  add_executable(${target} fuzz_${harness}.cpp)
  target_link_libraries(${target} PRIVATE hurdle::hurdle)
  set_target_properties(${target} PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  # Assertions stay on (HURDLE_ASSERT, Eigen's index checks), whatever the build type.
  target_compile_options(${target} PRIVATE
    -UNDEBUG -g -O1 -fno-omit-frame-pointer
    -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
# The same layers harness with -DNDEBUG: the checks must not rest on assertions.
add_executable(hurdle_fuzz_layers_ndebug fuzz_layers.cpp)
target_link_libraries(hurdle_fuzz_layers_ndebug PRIVATE hurdle::hurdle)
set_target_properties(hurdle_fuzz_layers_ndebug PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
target_compile_options(hurdle_fuzz_layers_ndebug PRIVATE
  -DNDEBUG -g -O1 -fno-omit-frame-pointer
  -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
target_link_options(hurdle_fuzz_layers_ndebug PRIVATE -fsanitize=fuzzer,address,undefined)
# For the long runs (>= 10^7 inputs, README.md): UBSan and the harness's own
# checks, assertions on, without ASan's ~10x slowdown.
add_executable(hurdle_fuzz_layers_long fuzz_layers.cpp)
target_link_libraries(hurdle_fuzz_layers_long PRIVATE hurdle::hurdle)
set_target_properties(hurdle_fuzz_layers_long PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
target_compile_options(hurdle_fuzz_layers_long PRIVATE
  -UNDEBUG -g -O2 -fsanitize=fuzzer,undefined -fno-sanitize-recover=undefined)
target_link_options(hurdle_fuzz_layers_long PRIVATE -fsanitize=fuzzer,undefined)
