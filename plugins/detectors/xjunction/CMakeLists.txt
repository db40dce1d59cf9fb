# The X-junction corner fit shared by the chessboard and ChArUco frontends;
# xjunction.h is visible to them and to the tests.
add_library(rwhe_xjunction OBJECT xjunction.cc)
target_include_directories(rwhe_xjunction PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rwhe_xjunction PUBLIC opencv_core opencv_imgproc Eigen3::Eigen)
# The fit's kernel clamps with a compare: GCC vectorises that select only
# when floating-point operations may be assumed not to trap (nothing here
# reads the FP exception flags).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(rwhe_xjunction PRIVATE -fno-trapping-math)
endif()
rwhe_warnings(rwhe_xjunction)
