# The ODE quadruped: a Bioloid-sized robot that learns, with hurdle, to step
# over an obstacle. The simulation (robot, world, sensors, trials, scenarios)
# is a static library so tests/test_sim.cpp can drive it; main.cpp is the CLI.
find_package(CLI11 CONFIG QUIET)
find_package(nlohmann_json 3 CONFIG QUIET)

add_library(hurdle_quadruped_sim STATIC
  robot.cpp
  world.cpp
  sensors.cpp
  scenario.cpp
  scenarios_ch5.cpp)
target_include_directories(hurdle_quadruped_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hurdle_quadruped_sim PUBLIC hurdle::hurdle PkgConfig::ODE PRIVATE hurdle_warnings)
target_compile_features(hurdle_quadruped_sim PUBLIC cxx_std_17)
if(TARGET nlohmann_json::nlohmann_json)
  target_link_libraries(hurdle_quadruped_sim PUBLIC nlohmann_json::nlohmann_json)
endif()

add_executable(hurdle_quadruped main.cpp)
target_link_libraries(hurdle_quadruped PRIVATE hurdle_quadruped_sim hurdle::hurdle hurdle_warnings PkgConfig::ODE)
if(TARGET CLI11::CLI11)
  target_link_libraries(hurdle_quadruped PRIVATE CLI11::CLI11)
endif()
