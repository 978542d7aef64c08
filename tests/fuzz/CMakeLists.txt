# libFuzzer harness of the controller and the state-file loader (README.md).
# Added by tests/CMakeLists.txt only with HURDLE_BUILD_FUZZERS=ON and clang.
add_executable(hurdle_fuzz_controller fuzz_controller.cpp)
target_link_libraries(hurdle_fuzz_controller PRIVATE hurdle::hurdle)
set_target_properties(hurdle_fuzz_controller PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
# Assertions stay on (HURDLE_ASSERT, Eigen's index checks), whatever the build type.
target_compile_options(hurdle_fuzz_controller PRIVATE
  -UNDEBUG -g -O1 -fno-omit-frame-pointer
  -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
target_link_options(hurdle_fuzz_controller PRIVATE -fsanitize=fuzzer,address,undefined)
