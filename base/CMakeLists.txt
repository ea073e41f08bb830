# hips_base: the basic layer. Depends on nothing of the project (Eigen, for the conditioning
# check, and CLI11, header-only, for the command line): bounded text formatting into fixed
# buffers, checked number parsing and line reading, bounded file reading, checked time
# arithmetic, the table of physical ranges, WGS-84 geodesy and the command line every subcommand
# parses its arguments with. The guarded TOML access (toml.hpp, toml_guard.hpp, toml_file.hpp) is
# header-only: a target that includes it adds ${TOMLPP_INCLUDE_DIR} (toml++) to its own include
# path.
add_library(hips_base text_writer.cpp parse.cpp text_file.cpp ranges.cpp geodesy.cpp
  command_line.cpp)
hips_expose_headers(hips_base base)
target_link_libraries(hips_base PUBLIC Eigen3::Eigen CLI11::CLI11)
hips_set_warnings(hips_base)
