# The ODE quadruped: a Bioloid-sized robot that learns, with hurdle, to step
# over an obstacle. The simulation (robot, world, sensors, trials, scenarios)
# is a static library so tests/test_sim.cpp can drive it; main.cpp is the CLI.
# scenarios/ holds one file per experiment (scenario.cpp registers them) and
# the machinery they share: trial_plan.cpp (trials) and stream_run.cpp
# (detection runs).
find_package(CLI11 CONFIG QUIET)
find_package(nlohmann_json 3 CONFIG QUIET)
find_package(urdfdom CONFIG REQUIRED)
find_package(ZLIB REQUIRED)

add_library(hurdle_quadruped_sim STATIC
  robot.cpp
  robot_file.cpp
  world.cpp
  sensors.cpp
  scenario.cpp
  scenarios/trial_plan.cpp
  scenarios/stream_run.cpp
  scenarios/walk.cpp
  scenarios/learn_fixed.cpp
  scenarios/reflex_sweep.cpp
  scenarios/detect.cpp
  scenarios/gait_switch.cpp
  scenarios/noise.cpp
  scenarios/learn_two.cpp
  scenarios/learn_shift.cpp
  scenarios/learn_many.cpp
  campaign.cpp
  pose_log.cpp)
target_include_directories(hurdle_quadruped_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hurdle_quadruped_sim PUBLIC hurdle::hurdle PkgConfig::ODE PRIVATE hurdle_warnings)
target_compile_features(hurdle_quadruped_sim PUBLIC cxx_std_17)
# The robot files; a bare name (--robot aibo) resolves here.
target_link_libraries(hurdle_quadruped_sim PRIVATE urdfdom::urdfdom_model ZLIB::ZLIB)
target_compile_definitions(hurdle_quadruped_sim PRIVATE
  HURDLE_QUADRUPED_ROBOTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/robots")
if(TARGET nlohmann_json::nlohmann_json)
  target_link_libraries(hurdle_quadruped_sim PUBLIC nlohmann_json::nlohmann_json)
endif()

# The version and commit every JSON summary records, refreshed at each build.
set(HURDLE_BUILD_INFO ${CMAKE_CURRENT_BINARY_DIR}/generated/hurdle_build_info.hpp)
add_custom_target(hurdle_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${HURDLE_BUILD_INFO}
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${HURDLE_BUILD_INFO}
  COMMENT "hurdle build info (git commit)")

# The replay page of --poses logs (replay/: three.js from npm, bundled here).
add_subdirectory(replay)

add_executable(hurdle_quadruped main.cpp cli/run_cli.cpp cli/sweep.cpp cli/output_paths.cpp)
add_dependencies(hurdle_quadruped hurdle_build_info)
if(TARGET hurdle_replay)
  target_compile_definitions(hurdle_quadruped PRIVATE HURDLE_REPLAY_DIR="${HURDLE_REPLAY_DIR}")
endif()
target_include_directories(hurdle_quadruped PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(hurdle_quadruped PRIVATE hurdle_quadruped_sim hurdle::hurdle hurdle_warnings PkgConfig::ODE)
if(TARGET CLI11::CLI11)
  target_link_libraries(hurdle_quadruped PRIVATE CLI11::CLI11)
endif()

# The CLI refuses bad options before any simulation. Without its checks each
# of these ran a meaningless scenario, aborted inside ODE (a negative box
# size), wrapped around (an unsigned seed) or, for --dt above the
# controller's max_dt, never ended its first trial.
if(HURDLE_BUILD_TESTS)
  function(hurdle_cli_test name expected)
    add_test(NAME cli_${name} COMMAND hurdle_quadruped ${ARGN} -q)
    set_tests_properties(cli_${name} PROPERTIES LABELS "sim" PASS_REGULAR_EXPRESSION "${expected}" TIMEOUT 60)
  endfunction()
  hurdle_cli_test(rejects_zero_trials "--trials: Value 0 not in range" learn-fixed --trials 0)
  hurdle_cli_test(rejects_dt_beyond_max "--dt: Value 0.5 not in range" learn-fixed --dt 0.5)
  hurdle_cli_test(rejects_negative_obstacle "--obstacle-height: Value -0.01 not in range" learn-fixed
                  --obstacle-height -0.01)
  hurdle_cli_test(rejects_negative_seed "--seed: must be a non-negative integer, got -5" walk --seed -5)
  hurdle_cli_test(rejects_distance_text "--distance 'abc' is not a positive number" learn-fixed --distance abc)
  hurdle_cli_test(rejects_zero_positions "--aps: Value 0 not in range" learn-many --aps 0)
  hurdle_cli_test(rejects_zero_obstacle_width "--obstacle-width: Value 0 not in range" learn-fixed --obstacle-width 0)
  hurdle_cli_test(rejects_unknown_weight_update "--weight-update: hebbian not in" learn-fixed --weight-update hebbian)
  hurdle_cli_test(rejects_zero_lift_off_tolerance "--lift-off-tolerance: Value 0 not in range" learn-fixed
                  --lift-off-tolerance 0)
  # and still takes good ones: one stride of the walk scenario
  hurdle_cli_test(accepts_a_walk "VERDICT: walks straight" walk --strides 1 --seed 2 --dt 0.002)

  # A bad robot file is refused with exit 2 and a message naming the file,
  # the element and the problem; the fixtures are in robots/test.
  set(bad ${CMAKE_CURRENT_SOURCE_DIR}/robots/test)
  function(hurdle_robot_test name expected file)
    add_test(NAME robot_${name}
             COMMAND ${CMAKE_COMMAND} -DEXPECT=${expected} -P ${bad}/expect_error.cmake --
                     $<TARGET_FILE:hurdle_quadruped> walk --strides 1 -q --robot ${bad}/${file})
    set_tests_properties(robot_${name} PROPERTIES LABELS "sim" TIMEOUT 120)
  endfunction()
  hurdle_robot_test(malformed_urdf "malformed.urdf: not a URDF urdfdom can read" malformed_urdf.json)
  hurdle_robot_test(malformed_json "malformed.json: not valid JSON: .*line 5, column 3" malformed.json)
  hurdle_robot_test(missing_file "no_such_robot.json: cannot open" no_such_robot.json)
  hurdle_robot_test(missing_joint "missing_joint.json: legs.right_fore.knee: joint 'rf_knie' is not in .*bioloid.urdf"
                    missing_joint.json)
  hurdle_robot_test(zero_mass "tiny_zero_mass.urdf: link 'torso': mass must be > 0 kg, got 0" zero_mass.json)
  hurdle_robot_test(negative_box "tiny_negative_box.urdf: link 'torso' collision 'torso': box sizes must be > 0 m"
                    negative_box.json)
  hurdle_robot_test(negative_height "negative_height.json: range_sensors.height: must be in \\(0, 10\\], got -0.1"
                    negative_height.json)
  hurdle_robot_test(grid_mismatch
                    "grid_mismatch.json: learner.sensors: the learner's grid has 5 sensors but range_sensors.count is 10"
                    grid_mismatch.json)
  hurdle_robot_test(falls_in_warm_up "falls.json: the robot fell in the warm-up" falls.json)
  # The built-in robots by name.
  hurdle_cli_test(aibo_walks "VERDICT: walks straight" walk --robot aibo --strides 3)

  # The pose log: a path it cannot write is refused before the run; recording
  # changes nothing in the run (and leaves the log the browser test replays).
  add_test(NAME cli_rejects_poses_path
           COMMAND ${CMAKE_COMMAND} "-DEXPECT=--poses '/nonexistent/dir/run.poses.gz': directory '/nonexistent/dir' does not exist"
                   -P ${bad}/expect_error.cmake -- $<TARGET_FILE:hurdle_quadruped> learn-fixed --trials 1 -q
                   --poses /nonexistent/dir/run.poses.gz)
  add_test(NAME cli_rejects_poses_rate
           COMMAND ${CMAKE_COMMAND} "-DEXPECT=--poses-rate 2000.* is above one frame per tick"
                   -P ${bad}/expect_error.cmake -- $<TARGET_FILE:hurdle_quadruped> learn-fixed --trials 1 -q
                   --poses ${CMAKE_CURRENT_BINARY_DIR}/rate.poses.gz --poses-rate 2000)
  set_tests_properties(cli_rejects_poses_path cli_rejects_poses_rate PROPERTIES LABELS "sim" TIMEOUT 60)
  add_test(NAME poses_same_run
           COMMAND ${CMAKE_COMMAND} -DBIN=$<TARGET_FILE:hurdle_quadruped> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/poses-test
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/replay/same_run.cmake)
  set_tests_properties(poses_same_run PROPERTIES LABELS "sim;browser" TIMEOUT 120 FIXTURES_SETUP pose_log)

  # The figures (plot/): Debian's python with matplotlib and numpy draws
  # them; without those packages a script names them instead of a traceback
  # (python -S hides Debian's dist-packages).
  find_program(HURDLE_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(HURDLE_SYSTEM_PYTHON)
    execute_process(COMMAND ${HURDLE_SYSTEM_PYTHON} -c "import matplotlib, numpy" RESULT_VARIABLE has_mpl
                    OUTPUT_QUIET ERROR_QUIET)
    if(has_mpl EQUAL 0)
      add_test(NAME plots_scenario
               COMMAND ${CMAKE_COMMAND} -DBIN=$<TARGET_FILE:hurdle_quadruped> -DPYTHON=${HURDLE_SYSTEM_PYTHON}
                       -DPLOT=${CMAKE_CURRENT_SOURCE_DIR}/plot -DWORK=${CMAKE_CURRENT_BINARY_DIR}/plots-test
                       -P ${CMAKE_CURRENT_SOURCE_DIR}/plot/figures_test.cmake)
      set_tests_properties(plots_scenario PROPERTIES LABELS "sim;plots" TIMEOUT 180)
    endif()
    add_test(NAME plots_name_missing_packages
             COMMAND ${HURDLE_SYSTEM_PYTHON} -S ${CMAKE_CURRENT_SOURCE_DIR}/plot/plot_scenario.py .)
    set_tests_properties(plots_name_missing_packages PROPERTIES LABELS "plots" TIMEOUT 30
                         PASS_REGULAR_EXPRESSION "python3-numpy and python3-matplotlib missing.*apt-get install")
  endif()
endif()

# Campaigns (hurdle_quadruped sweep), end to end: tests/campaign/sweep_cli.py.
if(HURDLE_BUILD_TESTS)
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    foreach(case identical resume merge failed_runs bad_input emit_slurm)
      add_test(NAME campaign_${case}
               COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/tests/campaign/sweep_cli.py
                       $<TARGET_FILE:hurdle_quadruped> ${case} ${CMAKE_CURRENT_BINARY_DIR}/campaign-tests)
      set_tests_properties(campaign_${case} PROPERTIES LABELS "campaign;sim" TIMEOUT 300)
    endforeach()
  endif()
endif()

# A campaign on a real single-node Slurm (label cluster): tests/cluster/.
# The fixture starts munged, slurmctld and slurmd in a scratch directory and
# stops them after; it needs Debian's slurm-wlm and munge and root.
if(HURDLE_BUILD_TESTS)
  find_program(HURDLE_SLURMCTLD slurmctld PATHS /usr/sbin)
  find_program(HURDLE_MUNGED munged PATHS /usr/sbin)
  if(HURDLE_SLURMCTLD AND HURDLE_MUNGED AND Python3_Interpreter_FOUND)
    set(slurm_dir ${CMAKE_CURRENT_BINARY_DIR}/slurm)
    add_test(NAME cluster_slurm_up COMMAND sh ${PROJECT_SOURCE_DIR}/tests/cluster/slurm.sh up ${slurm_dir})
    add_test(NAME cluster_slurm_down COMMAND sh ${PROJECT_SOURCE_DIR}/tests/cluster/slurm.sh down ${slurm_dir})
    add_test(NAME cluster_sweep_on_slurm
             COMMAND sh ${PROJECT_SOURCE_DIR}/tests/cluster/sweep_on_slurm.sh $<TARGET_FILE:hurdle_quadruped>
                     ${slurm_dir} ${CMAKE_CURRENT_BINARY_DIR}/slurm-work)
    set_tests_properties(cluster_slurm_up PROPERTIES FIXTURES_SETUP slurm LABELS cluster TIMEOUT 120 RESOURCE_LOCK slurm)
    set_tests_properties(cluster_slurm_down PROPERTIES FIXTURES_CLEANUP slurm LABELS cluster TIMEOUT 60 RESOURCE_LOCK slurm)
    set_tests_properties(cluster_sweep_on_slurm PROPERTIES FIXTURES_REQUIRED slurm LABELS cluster TIMEOUT 600
                         RESOURCE_LOCK slurm)
  else()
    message(STATUS "hurdle: slurm-wlm or munge not installed; the cluster tests are not registered")
  endif()
endif()
