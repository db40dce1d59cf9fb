add_subdirectory(calibrate)
add_subdirectory(make_dataset)
add_subdirectory(reproduce)
add_subdirectory(benchmark)
