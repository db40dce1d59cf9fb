rwhe_add_tool(study SOURCES study.cc study_output.cc PLUGINS
              LIBS rwhe::report nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
