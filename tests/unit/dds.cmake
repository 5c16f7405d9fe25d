# Unit tests of dds/: the perceptions' and exports' wire bounds (dds/convert.cpp; no DDS traffic).
firl_unit_test(test_wire_bounds SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_wire_bounds.cpp LIBS firl_dds)
# When an endpoint that has not matched is made again (dds/rematch.hpp; no DDS traffic).
firl_unit_test(test_rematch SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_rematch.cpp LIBS firl_dds)
# Whom an endpoint is matched with, and how an agent's heartbeat names its coordinators (no DDS traffic).
firl_unit_test(test_links SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_links.cpp LIBS firl_dds)
# The recipient filter's reading of serialized exports and its factory (dds/recipient_filter.hpp; no DDS traffic).
firl_unit_test(test_recipient_filter SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_recipient_filter.cpp LIBS firl_dds)
# Fast DDS's thread-id asserts answered from a per-thread cache (dds/thread_id.hpp; no DDS traffic).
firl_unit_test(test_thread_id SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_thread_id.cpp LIBS firl_dds)
# dds::Signal's two wake-ups, the one with a deadline other threads move (no DDS traffic).
firl_unit_test(test_signal SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_signal.cpp LIBS firl_dds)
# Which topics' readers share one RTPS entity id (dds/reader_entity.hpp; no DDS traffic).
firl_unit_test(test_reader_entity SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_reader_entity.cpp LIBS firl_dds)
# How many participants one host can run in a domain, by its ports (dds/participant.hpp; no DDS traffic).
firl_unit_test(test_domain_ports SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_domain_ports.cpp LIBS firl_dds)
