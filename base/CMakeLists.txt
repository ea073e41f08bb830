# hips_base: the basic layer. Depends on nothing of the project (Eigen, and CLI11 for the command
# line): bounded text formatting into fixed buffers, checked number parsing and line reading,
# bounded file reading, checked time arithmetic, the table of physical ranges and the command
# line of every subcommand (CLI11, header-only).
add_library(hips_base text_writer.cpp parse.cpp text_file.cpp ranges.cpp command_line.cpp)
hips_expose_headers(hips_base base)
target_link_libraries(hips_base PUBLIC Eigen3::Eigen CLI11::CLI11)
hips_set_warnings(hips_base)
