cmake_minimum_required(VERSION 3.21)
project(hurdle VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Online obstacle detection and step-over learning for CPG-driven legged robots")

# Options default to "am I the top-level project", so add_subdirectory(hurdle)
# in a user's tree builds only the library target.
set(HURDLE_TOP_LEVEL ${PROJECT_IS_TOP_LEVEL})
option(HURDLE_BUILD_TESTS "Build hurdle's tests" ${HURDLE_TOP_LEVEL})
option(HURDLE_BUILD_EXAMPLES "Build hurdle's examples" ${HURDLE_TOP_LEVEL})
option(HURDLE_BUILD_BENCHMARKS "Build hurdle's benchmarks" OFF)
set(HURDLE_TEST_CXX_STANDARDS "17;20" CACHE STRING "C++ standards the tests are built under")

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

add_library(hurdle INTERFACE)
add_library(hurdle::hurdle ALIAS hurdle)
target_include_directories(hurdle INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(hurdle INTERFACE cxx_std_17)
target_link_libraries(hurdle INTERFACE Eigen3::Eigen)

# ---- install / export -------------------------------------------------------
install(DIRECTORY include/hurdle DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS hurdle EXPORT hurdleTargets)
install(EXPORT hurdleTargets NAMESPACE hurdle:: DESTINATION ${CMAKE_INSTALL_DATADIR}/hurdle/cmake)
configure_package_config_file(cmake/hurdleConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/hurdleConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/hurdle/cmake)
# Header-only: the version file must not pin the consumer's pointer size.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/hurdleConfigVersion.cmake
  COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hurdleConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/hurdleConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_DATADIR}/hurdle/cmake)

# ---- warnings live in a private target, never on hurdle itself --------------
if(HURDLE_BUILD_TESTS OR HURDLE_BUILD_EXAMPLES OR HURDLE_BUILD_BENCHMARKS)
  add_library(hurdle_warnings INTERFACE)
  target_compile_options(hurdle_warnings INTERFACE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion>
    # GCC 12 reports false stringop-overflow warnings inside Eigen's SSE code.
    $<$<CXX_COMPILER_ID:GNU>:-Wno-stringop-overflow>)
endif()

if(HURDLE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HURDLE_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(HURDLE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
