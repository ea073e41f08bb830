# hips_export: what people and outside tools read -- map formats (GeoJSON, GPX, CSV), the
# Cursor-on-Target live feed over UDP, the ULog state log, and the `hips` subcommands for them.
add_library(hips_export
  track.cpp
  geodetic.cpp
  iso_time.cpp
  uncertainty.cpp
  map_formats.cpp
  cot.cpp
  cot_sender.cpp
  cot_output.cpp
  ulog_writer.cpp
  commands.cpp)
hips_expose_headers(hips_export firmware/exports)
target_link_libraries(hips_export PUBLIC hips_base hips_estimation PRIVATE hips_command_line)
hips_set_warnings(hips_export)
