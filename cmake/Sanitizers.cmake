# HIPS_SANITIZE=ON: AddressSanitizer + UndefinedBehaviorSanitizer on every target. With HIPS_FUZZ
# (clang) every library is also instrumented for libFuzzer's coverage, so one build serves the
# sanitized tests and the fuzz targets.
if(HIPS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
  if(HIPS_FUZZ)
    add_compile_options(-fsanitize=fuzzer-no-link)
  endif()
endif()
