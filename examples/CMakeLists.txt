# Examples: the minimal loop needs only hurdle; the ODE quadruped needs ODE.
file(GLOB HURDLE_SIMPLE_EXAMPLES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(source ${HURDLE_SIMPLE_EXAMPLES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(hurdle_${name} ${source})
  target_link_libraries(hurdle_${name} PRIVATE hurdle::hurdle hurdle_warnings)
endforeach()
# A user's own predictor and gain rule in the Controller, save/load and the
# conformance suite: built and run as a test.
if(HURDLE_BUILD_TESTS)
  add_test(NAME example_custom_policy COMMAND hurdle_custom_policy)
  set_tests_properties(example_custom_policy PROPERTIES LABELS "examples")
endif()

find_package(PkgConfig)
if(PkgConfig_FOUND)
  pkg_check_modules(ODE IMPORTED_TARGET ode)
endif()
if(ODE_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/ode_quadruped/CMakeLists.txt)
  add_subdirectory(ode_quadruped)
else()
  message(STATUS "hurdle: ODE not found (pkg-config ode); the ODE quadruped example is skipped")
endif()
