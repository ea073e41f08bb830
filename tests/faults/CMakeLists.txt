# Fault injection over the replay path and the navigator, plus the fuzz seeds and regressions
# replayed through the fuzz target functions (fuzz/targets, compiled here by GCC).
set(HIPS_FUZZ_DIR ${PROJECT_SOURCE_DIR}/fuzz)
hips_add_test(test_faults LABEL unit
  SOURCES test_replay_faults.cpp test_navigator_faults.cpp test_fuzz_inputs.cpp test_value_faults.cpp test_writer_extremes.cpp
          ${HIPS_FUZZ_DIR}/fuzz_support.cpp ${HIPS_FUZZ_DIR}/targets/recording.cpp
          ${HIPS_FUZZ_DIR}/targets/text_files.cpp ${HIPS_FUZZ_DIR}/targets/readers.cpp
          ${HIPS_FUZZ_DIR}/targets/outputs.cpp
  LIBS hips_cli_lib hips_playback hips_rfid hips_app hips_calibration hips_readers hips_device hips_export)
