rwhe_add_tool(reproduce SOURCES reproduce.cc PLUGINS LIBS nlohmann_json::nlohmann_json)
