# A board to print: the renderer's flat pattern (rwhe::sim) at a printer's dpi.
rwhe_add_tool(make_board SOURCES make_board.cc LIBS rwhe::sim)
