rwhe_add_tool(calibrate SOURCES calibrate.cc calibrate_output.cc PLUGINS
              LIBS rwhe::report nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
