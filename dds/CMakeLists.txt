add_library(firl_dds participant.cpp security.cpp convert.cpp recipient_filter.cpp reader_entity.cpp thread_id.cpp)
target_link_libraries(firl_dds PUBLIC firl_protocol firl_config firl_msgs fastrtps fastcdr PRIVATE OpenSSL::Crypto ${CMAKE_DL_LIBS})
target_compile_definitions(firl_dds PRIVATE
  FIRL_SOURCE_PROFILES="${CMAKE_SOURCE_DIR}/idl/profiles/firl_profiles.xml")
install(FILES ${CMAKE_SOURCE_DIR}/idl/profiles/firl_profiles.xml DESTINATION share/firl)

