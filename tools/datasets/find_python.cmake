# Sets HIPS_DATASETS_PYTHON to a python3 that imports numpy and h5py (Debian python3-numpy,
# python3-h5py), or leaves it empty. /usr/bin/python3 comes first: a pyenv or venv python3 earlier
# on PATH usually lacks the Debian modules.
if(NOT HIPS_DATASETS_PYTHON)
  find_program(HIPS_PATH_PYTHON3 NAMES python3)
  foreach(_py /usr/bin/python3 ${HIPS_PATH_PYTHON3})
    if(EXISTS "${_py}")
      execute_process(COMMAND "${_py}" -c "import numpy, h5py"
                      RESULT_VARIABLE _rv OUTPUT_QUIET ERROR_QUIET)
      if(_rv EQUAL 0)
        set(HIPS_DATASETS_PYTHON "${_py}" CACHE FILEPATH
            "python3 with numpy and h5py, for tools/datasets and tests/datasets")
        break()
      endif()
    endif()
  endforeach()
  if(NOT HIPS_DATASETS_PYTHON)
    message(WARNING "HIPS datasets: no python3 with numpy and h5py found (apt-get install "
                    "python3-numpy python3-h5py); the data-set tests are not registered")
  endif()
endif()
