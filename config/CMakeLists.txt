add_library(firl_config load.cpp scale.cpp)
target_link_libraries(firl_config PUBLIC firl_protocol PRIVATE yaml-cpp)
