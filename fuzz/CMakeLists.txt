# libFuzzer targets (HIPS_FUZZ=ON, clang only): one executable fuzz_<name> per parser of outside
# bytes. tools/fuzz.sh configures this build (clang++, -fsanitize=fuzzer-no-link,address,undefined
# on every library so the fuzzer sees their coverage), builds and runs the targets.
# The target functions themselves (hips_fuzz_targets) are plain C++ and are also compiled by GCC
# in tests/faults, which replays fuzz/corpus and fuzz/regressions in ctest.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "HIPS_FUZZ needs clang++ (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(HIPS_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)

add_library(hips_fuzz_targets STATIC
  fuzz_support.cpp
  targets/recording.cpp
  targets/text_files.cpp
  targets/readers.cpp
  targets/outputs.cpp
  # The unit's state file and pose sentence, without the device loop (not in the fuzz build).
  ${PROJECT_SOURCE_DIR}/firmware/device/state_file.cpp
  ${PROJECT_SOURCE_DIR}/firmware/device/pose_stream.cpp)
target_include_directories(hips_fuzz_targets PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hips_fuzz_targets PUBLIC hips_cli_lib hips_playback hips_rfid hips_app
  hips_calibration hips_readers hips_export hips_base)
target_compile_options(hips_fuzz_targets PRIVATE -fsanitize=fuzzer-no-link,address,undefined
  -fno-omit-frame-pointer)
hips_set_warnings(hips_fuzz_targets)

set(HIPS_FUZZ_TARGETS recording replay tag_map config calibration thingmagic r2000 tsl chafon hid
  replay_track state_pose)
foreach(t ${HIPS_FUZZ_TARGETS})
  add_executable(fuzz_${t} entry.cpp)
  target_compile_definitions(fuzz_${t} PRIVATE HIPS_FUZZ_FN=fuzz_${t})
  target_link_libraries(fuzz_${t} PRIVATE hips_fuzz_targets)
  target_compile_options(fuzz_${t} PRIVATE ${HIPS_FUZZ_FLAGS})
  target_link_options(fuzz_${t} PRIVATE ${HIPS_FUZZ_FLAGS})
  hips_set_warnings(fuzz_${t})
endforeach()
add_custom_target(hips_fuzz)
foreach(t ${HIPS_FUZZ_TARGETS})
  add_dependencies(hips_fuzz fuzz_${t})
endforeach()
