# Child-process management and signal handling shared by firl's executables and the tests.
add_library(firl_process process.cpp signals.cpp supervisor.cpp)
target_link_libraries(firl_process PUBLIC firl_protocol Threads::Threads)
if(TARGET firl_blas)  # builds with the learner: firl launch gives it its OpenBLAS settings
  target_link_libraries(firl_process PRIVATE firl_blas firl_config)
  target_compile_definitions(firl_process PRIVATE FIRL_LEARNER_BLAS=1)
endif()

# The firl command: launch, train, eval, plot (and record/replay with recorder/). No libtorch.
add_library(firl_report report.cpp)
target_link_libraries(firl_report PUBLIC firl_protocol PRIVATE nlohmann_json::nlohmann_json)

add_executable(firl firl_main.cpp)
target_link_libraries(firl PRIVATE firl_process firl_report firl_config firl_policy CLI11::CLI11)
target_compile_definitions(firl PRIVATE FIRL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(firl PRIVATE firl_recorder firl_viewer firl_dds)
install(TARGETS firl RUNTIME DESTINATION bin)
install(FILES firl.yaml DESTINATION share/firl/launch)
install(DIRECTORY scenarios DESTINATION share/firl/launch)
