# Child-process management and signal handling shared by firl's executables and the tests.
add_library(firl_process process.cpp signals.cpp)
target_link_libraries(firl_process PUBLIC firl_protocol Threads::Threads)
