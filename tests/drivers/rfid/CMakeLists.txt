# Reader codecs on the real byte vectors, parser robustness, and the termios driver on a pty.
hips_add_test(test_readers LABEL unit LOCK pty
  SOURCES test_thingmagic.cpp test_r2000.cpp test_tsl.cpp test_hid_codec.cpp test_chafon.cpp test_robustness.cpp
          test_pty_reader.cpp test_reader_factory.cpp test_serial_tag_reader.cpp
          test_reader_setup.cpp test_threaded_reader.cpp
  LIBS hips_readers hips_serial Threads::Threads hips_alloc_counter)
if(TARGET hips_hid)
  target_compile_definitions(test_readers PRIVATE HIPS_TEST_HAVE_HIDAPI=1)
endif()

if(TARGET hips_hid)
  hips_add_test(test_readers_hid LABEL unit SOURCES test_hidapi_stream.cpp LIBS hips_readers hips_hid)
endif()
