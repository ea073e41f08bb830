# hips_base: the basic layer. Depends on nothing of the project (Eigen only, for the conditioning
# check): bounded text formatting into fixed buffers, checked number parsing and line reading,
# bounded file reading, checked time arithmetic, the table of physical ranges and WGS-84 geodesy.
# The guarded TOML access (toml.hpp, toml_guard.hpp, toml_file.hpp) is header-only: a target that
# includes it adds ${TOMLPP_INCLUDE_DIR} (toml++) to its own include path.
add_library(hips_base text_writer.cpp parse.cpp text_file.cpp ranges.cpp geodesy.cpp)
hips_expose_headers(hips_base base)
target_link_libraries(hips_base PUBLIC Eigen3::Eigen)
hips_set_warnings(hips_base)

# hips_command_line: the command line every subcommand parses its arguments with (over CLI11,
# header-only). Its own library, so that only the commands carry it: hal, the drivers and the
# estimator link hips_base alone.
add_library(hips_command_line command_line.cpp)
target_link_libraries(hips_command_line PUBLIC hips_base CLI11::CLI11)
hips_set_warnings(hips_command_line)
