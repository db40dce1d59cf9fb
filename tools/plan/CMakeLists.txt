rwhe_add_tool(plan SOURCES plan.cc PLUGINS LIBS rwhe::sim rwhe::report nlohmann_json::nlohmann_json opencv_imgcodecs)
