# The replay page: three.js from npm (package.json + lock), bundled with
# esbuild into one classic script so the page also works opened as a file.
# Everything is staged into the build tree; nothing is written into the sources.
find_program(HURDLE_NPM npm)
find_program(HURDLE_NODE node)
if(NOT HURDLE_NPM OR NOT HURDLE_NODE)
  message(STATUS "hurdle: node or npm not found; the replay page and its browser test are not built")
  return()
endif()

set(stage ${CMAKE_CURRENT_BINARY_DIR})
set(src ${CMAKE_CURRENT_SOURCE_DIR})
add_custom_command(OUTPUT ${stage}/npm-ci.stamp
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src}/package.json ${src}/package-lock.json ${stage}
  COMMAND ${HURDLE_NPM} ci --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${stage}/npm-ci.stamp
  DEPENDS ${src}/package.json ${src}/package-lock.json
  WORKING_DIRECTORY ${stage}
  COMMENT "replay: npm ci (three, esbuild, puppeteer-core, pngjs)")
add_custom_command(OUTPUT ${stage}/page/replay.js
  COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=${stage}/node_modules ${stage}/node_modules/.bin/esbuild
          ${src}/src/main.js --bundle --format=iife --target=es2020 --minify --sourcemap --log-level=warning
          --outfile=${stage}/page/replay.js
  DEPENDS ${stage}/npm-ci.stamp ${src}/src/main.js ${src}/src/log.js
  COMMENT "replay: bundling the page")
set(staged "")
foreach(f index.html replay.css)
  add_custom_command(OUTPUT ${stage}/page/${f} COMMAND ${CMAKE_COMMAND} -E copy ${src}/${f} ${stage}/page/${f}
                     DEPENDS ${src}/${f})
  list(APPEND staged ${stage}/page/${f})
endforeach()
foreach(f serve.mjs browser.mjs export_mp4.mjs replay_test.mjs)
  add_custom_command(OUTPUT ${stage}/${f} COMMAND ${CMAKE_COMMAND} -E copy ${src}/${f} ${stage}/${f} DEPENDS ${src}/${f})
  list(APPEND staged ${stage}/${f})
endforeach()
add_custom_target(hurdle_replay ALL DEPENDS ${stage}/page/replay.js ${staged})
set(HURDLE_REPLAY_DIR ${stage} PARENT_SCOPE)

# The page in a real browser (Debian's chromium, WebGL by SwiftShader) on the
# log poses_same_run records: trial and signal counts, no console error, the
# robot on a screenshot, and clear messages for a cut and a foreign file.
find_program(HURDLE_CHROMIUM NAMES chromium chromium-browser)
if(HURDLE_BUILD_TESTS AND HURDLE_CHROMIUM)
  get_filename_component(work ${CMAKE_CURRENT_BINARY_DIR}/../poses-test ABSOLUTE)
  add_test(NAME browser_replay
           COMMAND ${HURDLE_NODE} ${stage}/replay_test.mjs --chromium ${HURDLE_CHROMIUM} --log ${work}/run.poses.gz
                   --summary ${work}/poses.json --screenshot ${work}/step_over.png)
  set_tests_properties(browser_replay PROPERTIES LABELS "browser" TIMEOUT 120 FIXTURES_REQUIRED pose_log)
  find_program(HURDLE_FFMPEG ffmpeg)
  if(HURDLE_FFMPEG)
    add_test(NAME browser_mp4_export
             COMMAND ${HURDLE_NODE} ${stage}/export_mp4.mjs ${work}/run.poses.gz ${work}/trial1.mp4 --trial 1
                     --seconds 0.5 --size 320x240 --chromium ${HURDLE_CHROMIUM} --check)
    set_tests_properties(browser_mp4_export PROPERTIES LABELS "browser" TIMEOUT 120 FIXTURES_REQUIRED pose_log)
  endif()
elseif(HURDLE_BUILD_TESTS)
  message(STATUS "hurdle: chromium not found; the replay page's browser test is not registered")
endif()
