# Include paths per library, so that a wrong include fails to compile.
#
# Every #include is spelled from the repository root ("firmware/rfid/tag_map.hpp"), but the root
# itself is on no library's include path. Instead each library exposes the headers of the folder
# it owns: hips_expose_headers(TARGET FOLDER) links each FOLDER/*.hpp into a directory of the
# build tree under the same relative path, and puts that directory on TARGET's public include
# path. A file therefore reaches the headers of its own library and of the libraries it links,
# and nothing else: hal/ including firmware/, or the estimator including the device loop, is
# "No such file or directory". docs/design.md "Layers" says which folder may link which.
# Tests, tools and the fuzz targets sit above every layer and keep the root.
set(HIPS_HEADER_TREE "${PROJECT_BINARY_DIR}/include")
file(REMOVE_RECURSE "${HIPS_HEADER_TREE}")   # links of deleted or moved headers go too

function(hips_expose_headers target folder)
  string(REPLACE "/" "_" key "${folder}")
  set(root "${HIPS_HEADER_TREE}/${key}")
  file(MAKE_DIRECTORY "${root}/${folder}")
  file(GLOB headers CONFIGURE_DEPENDS RELATIVE "${PROJECT_SOURCE_DIR}/${folder}"
       "${PROJECT_SOURCE_DIR}/${folder}/*.hpp")
  foreach(h IN LISTS headers)
    file(CREATE_LINK "${PROJECT_SOURCE_DIR}/${folder}/${h}" "${root}/${folder}/${h}" SYMBOLIC)
  endforeach()
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(${target} INTERFACE "${root}")
  else()
    target_include_directories(${target} PUBLIC "${root}")
  endif()
endfunction()
