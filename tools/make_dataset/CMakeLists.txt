# The renderer and the generator are the rwhe::sim library (core/sim); the
# generator's check runs the project's detectors, so the plugins are linked.
rwhe_add_tool(make_dataset SOURCES make_dataset.cc PLUGINS LIBS rwhe::sim)
