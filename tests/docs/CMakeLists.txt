# Every shell command of README.md and docs/*.md, run verbatim after the quick start (which the
# test runs first, as the README does). Label `docs`: not a unit test; it builds the release tree
# (tools/quickstart.sh, `cmake --build --preset release`), so run it on its own:
#   ctest --test-dir build/release -L docs --output-on-failure
# `run_doc_commands.py --list` shows what runs and what is skipped, and why.
# The script needs the standard library only; /usr/bin/python3 first, as tools/datasets does.
find_program(HIPS_DOCS_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(HIPS_DOCS_PYTHON3 NAMES python3 REQUIRED)
add_test(NAME docs_commands
  COMMAND ${HIPS_DOCS_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/run_doc_commands.py
          --source ${PROJECT_SOURCE_DIR})
set_tests_properties(docs_commands PROPERTIES LABELS docs TIMEOUT 7200 RUN_SERIAL TRUE
                     ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
# The extractor itself (which blocks are commands, the skips, running a block): a unit test.
add_test(NAME docs_command_extraction
  COMMAND ${HIPS_DOCS_PYTHON3} -m unittest -v test_doc_commands
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(docs_command_extraction PROPERTIES LABELS unit TIMEOUT 120
                     ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
# The layering of docs/design.md ("Layers"): every folder's includes and CMake links against its row.
add_test(NAME layers
  COMMAND ${HIPS_DOCS_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py --source ${PROJECT_SOURCE_DIR})
set_tests_properties(layers PROPERTIES LABELS unit TIMEOUT 60 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
add_test(NAME layers_check_self_test
  COMMAND ${HIPS_DOCS_PYTHON3} -m unittest -v test_check_layers
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(layers_check_self_test PROPERTIES LABELS unit TIMEOUT 60
                     ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
# The same layering enforced by the compiler: a lower layer's include path does not reach a
# higher layer's headers (cmake/Headers.cmake). One case per boundary the layers table draws.
function(hips_include_path_test name target allowed forbidden)
  add_test(NAME include_path_${name}
    COMMAND ${CMAKE_COMMAND} -DCXX=${CMAKE_CXX_COMPILER}
            "-DINCLUDES=$<JOIN:$<TARGET_PROPERTY:${target},INCLUDE_DIRECTORIES>,|>"
            -DALLOWED=${allowed} -DFORBIDDEN=${forbidden}
            -DWORK=${CMAKE_CURRENT_BINARY_DIR}/include_path_${name}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_include_paths.cmake)
  set_tests_properties(include_path_${name} PROPERTIES LABELS unit TIMEOUT 60)
endfunction()
hips_include_path_test(hal hips_playback hal/byte_stream.hpp firmware/estimation/types.hpp)
hips_include_path_test(drivers hips_readers drivers/rfid/frame_parser.hpp firmware/app/navigator.hpp)
hips_include_path_test(estimation hips_estimation base/types.hpp firmware/app/navigator.hpp)
hips_include_path_test(app hips_app firmware/rfid/tag_map.hpp firmware/device/device_loop.hpp)
# The code follows .clang-format (Debian 12's clang-format 14; skipped where it is absent).
find_program(HIPS_CLANG_FORMAT NAMES clang-format-14 clang-format)
add_test(NAME format COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${PROJECT_SOURCE_DIR}
                             ${HIPS_CLANG_FORMAT})
set_tests_properties(format PROPERTIES LABELS unit TIMEOUT 300 SKIP_RETURN_CODE 77)
