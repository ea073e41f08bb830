if(TARGET hips_sim)
  hips_add_test(test_walk_accuracy LABEL accuracy
    SOURCES test_walk_accuracy.cpp test_rfid_accuracy.cpp test_gait_robustness.cpp walk_eval.cpp LIBS hips_cli_lib hips_sim)
endif()
