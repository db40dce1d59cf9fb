# A project outside the tree that uses an installed rwhe, as a user's would:
# find_package(rwhe) and the exported targets only. run_consumer.cmake (a
# ctest test) installs the build into a temporary prefix, builds this against
# it and runs it.
cmake_minimum_required(VERSION 3.16)
project(rwhe_consumer LANGUAGES CXX)
find_package(rwhe 0.1 REQUIRED)
add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE rwhe::core rwhe::plugins rwhe::sim)
# As Ubuntu's and some distributions' toolchains link by default: the
# plugins library must stay needed although no function of it is called.
target_link_options(consumer PRIVATE "LINKER:--as-needed")
