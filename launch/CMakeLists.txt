# Child-process management shared by `firl` and the multi-process tests.
add_library(firl_process process.cpp)
target_link_libraries(firl_process PUBLIC firl_protocol)
