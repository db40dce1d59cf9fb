# bag2dataset (Python, rosbags from PyPI): build/bin/bag2dataset is a
# wrapper that runs bag2dataset.py with the venv BUILD/venv, made by
# tools/setup_venv.sh (tools/setup.sh runs it). Without the venv it says
# which command makes it.
set(RWHE_VENV_DIR ${PROJECT_BINARY_DIR}/venv)
configure_file(bag2dataset.sh.in ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/bag2dataset @ONLY
  FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
  WORLD_EXECUTE)
