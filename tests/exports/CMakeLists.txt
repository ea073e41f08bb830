hips_add_test(test_export LABEL unit
  SOURCES test_geodetic.cpp test_track_csv.cpp test_map_formats.cpp test_cot.cpp test_ulog.cpp
          test_commands.cpp test_uncertainty.cpp
  LIBS hips_export hips_alloc_counter)

# The pyulog cross-check and the plot smoke test run Python; run_with_python.sh exits 77 (skip)
# when no interpreter has the optional module.
add_executable(ulog_sample_writer ulog_sample_writer.cpp)
target_include_directories(ulog_sample_writer PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(ulog_sample_writer PRIVATE hips_export)
hips_set_warnings(ulog_sample_writer)

add_test(NAME export_ulog_pyulog
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_with_python.sh pyulog,numpy
          ${CMAKE_CURRENT_SOURCE_DIR}/check_pyulog.py $<TARGET_FILE:ulog_sample_writer>
          ${CMAKE_CURRENT_BINARY_DIR}/pyulog_sample.ulg)
set_tests_properties(export_ulog_pyulog PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 120)

add_test(NAME export_plot_smoke
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_with_python.sh matplotlib,numpy
          ${CMAKE_CURRENT_SOURCE_DIR}/check_plot.py ${PROJECT_SOURCE_DIR}/tools/plot/hips_plot.py
          ${CMAKE_CURRENT_BINARY_DIR}/plot_smoke)
set_tests_properties(export_plot_smoke PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 300)
