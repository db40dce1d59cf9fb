rwhe_add_tool(plan SOURCES plan.cc PLUGINS LIBS rwhe::sim nlohmann_json::nlohmann_json)
