# hips_base: the basic layer. Depends on nothing of the project (Eigen only, for the conditioning
# check): bounded text formatting into fixed buffers, checked number parsing and line reading,
# bounded file reading, checked time arithmetic and the table of physical ranges.
add_library(hips_base text_writer.cpp parse.cpp text_file.cpp ranges.cpp)
hips_expose_headers(hips_base base)
target_link_libraries(hips_base PUBLIC Eigen3::Eigen)
hips_set_warnings(hips_base)
