# One executable per test area: tests/test_<area>.cpp -> hurdle_test_<area>[_cxxNN].
# Every area is built under each standard in HURDLE_TEST_CXX_STANDARDS, and
# each Catch2 test case becomes a CTest test labelled with its area.
find_package(Catch2 REQUIRED)
include(Catch)

file(GLOB HURDLE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)

function(hurdle_add_test_area source std)
  get_filename_component(area ${source} NAME_WE)
  string(REGEX REPLACE "^test_" "" area ${area})
  set(target hurdle_test_${area}_cxx${std})
  add_executable(${target} ${source})
  target_link_libraries(${target} PRIVATE hurdle::hurdle hurdle_warnings Catch2::Catch2WithMain)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  set_target_properties(${target} PROPERTIES CXX_STANDARD ${std} CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  # Areas may add their own needs (e.g. sim links the ODE example's code).
  if(COMMAND hurdle_test_area_${area})
    cmake_language(CALL hurdle_test_area_${area} ${target})
  endif()
  catch_discover_tests(${target}
    TEST_PREFIX "${area}.cxx${std}: "
    PROPERTIES LABELS "${area};cxx${std}")
endfunction()

# Hooks for areas with extra dependencies live in tests/cmake/<area>.cmake.
file(GLOB HURDLE_TEST_AREA_HOOKS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmake/*.cmake)
foreach(hook ${HURDLE_TEST_AREA_HOOKS})
  include(${hook})
endforeach()

foreach(std ${HURDLE_TEST_CXX_STANDARDS})
  foreach(source ${HURDLE_TEST_SOURCES})
    hurdle_add_test_area(${source} ${std})
  endforeach()
endforeach()

# Every public header compiles on its own (C++17, the floor).
file(GLOB_RECURSE HURDLE_PUBLIC_HEADERS CONFIGURE_DEPENDS
     RELATIVE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/include/hurdle/*.hpp)
list(FILTER HURDLE_PUBLIC_HEADERS EXCLUDE REGEX "/detail/")
set(self_contained_sources "")
foreach(header ${HURDLE_PUBLIC_HEADERS})
  string(MAKE_C_IDENTIFIER ${header} stem)
  set(src ${CMAKE_CURRENT_BINARY_DIR}/self_contained/${stem}.cpp)
  file(CONFIGURE OUTPUT ${src} CONTENT "#include <${header}>\n#include <${header}>\n")
  list(APPEND self_contained_sources ${src})
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/self_contained/main.cpp CONTENT "int main() { return 0; }\n")
add_executable(hurdle_headers_self_contained ${self_contained_sources} ${CMAKE_CURRENT_BINARY_DIR}/self_contained/main.cpp)
target_link_libraries(hurdle_headers_self_contained PRIVATE hurdle::hurdle hurdle_warnings)
set_target_properties(hurdle_headers_self_contained PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
# Nothing here runs: compile without optimisation, it only checks includes.
target_compile_options(hurdle_headers_self_contained PRIVATE -O0)
add_test(NAME headers_self_contained COMMAND hurdle_headers_self_contained)
set_tests_properties(headers_self_contained PROPERTIES LABELS "build")

# A tiny consumer configured against the installed package and against
# add_subdirectory: both must find hurdle::hurdle and build.
add_test(NAME install_and_consume
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
    -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
set_tests_properties(install_and_consume PROPERTIES LABELS "build" TIMEOUT 300)

# libFuzzer harness (tests/fuzz/README.md): clang only, off by default.
option(HURDLE_BUILD_FUZZERS "Build the libFuzzer harness in tests/fuzz (clang only)" OFF)
if(HURDLE_BUILD_FUZZERS AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_subdirectory(fuzz)
endif()
