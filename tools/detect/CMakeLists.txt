rwhe_add_tool(detect SOURCES detect.cc PLUGINS
              LIBS opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
