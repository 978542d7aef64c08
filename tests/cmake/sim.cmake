# The sim area (tests/test_sim.cpp) drives the ODE quadruped example's
# library. tests/ is configured before examples/, so the link is decided at
# the end of the top-level directory, once we know whether
# examples/ode_quadruped defined hurdle_quadruped_sim (it needs ODE). Without
# it the test compiles to a single skipped case.
function(hurdle_test_area_sim target)
  set_property(GLOBAL APPEND PROPERTY HURDLE_SIM_TEST_TARGETS ${target})
  get_property(deferred GLOBAL PROPERTY HURDLE_SIM_TEST_DEFERRED)
  if(NOT deferred)
    set_property(GLOBAL PROPERTY HURDLE_SIM_TEST_DEFERRED TRUE)
    cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL hurdle_test_area_sim_link)
  endif()
endfunction()

function(hurdle_test_area_sim_link)
  get_property(targets GLOBAL PROPERTY HURDLE_SIM_TEST_TARGETS)
  foreach(target ${targets})
    if(TARGET hurdle_quadruped_sim)
      target_link_libraries(${target} PRIVATE hurdle_quadruped_sim)
      target_compile_definitions(${target} PRIVATE HURDLE_SIM_AVAILABLE=1)
    else()
      message(STATUS "hurdle: ${target} has no ODE example to drive; its test case is skipped")
    endif()
  endforeach()
endfunction()
