# hips_rfid: the tag map and the RFID position / heading corrections. Eigen only (via
# hips_estimation); allocates at load and construction, never per read.
add_library(hips_rfid tag_map.cpp rfid_corrector.cpp)
hips_expose_headers(hips_rfid firmware/rfid)
target_link_libraries(hips_rfid PUBLIC hips_estimation)
hips_set_warnings(hips_rfid)
