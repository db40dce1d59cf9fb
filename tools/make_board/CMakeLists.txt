# A board to print: the renderer's flat pattern (rwhe::sim) at a printer's dpi.
add_executable(make_board make_board.cc)
target_link_libraries(make_board PRIVATE rwhe::sim rwhe::core rwhe_tool_common CLI11::CLI11)
target_compile_options(make_board PRIVATE -Wall -Wextra)
