# The protobuf messages, generated into one static library. Generated code
# is compiled without CHUTE_WARNINGS, and its include directory is SYSTEM so
# that our warnings do not fire on generated headers either.
add_library(chute_proto STATIC chute/v1/job_spec.proto)
protobuf_generate(TARGET chute_proto LANGUAGE cpp)
target_include_directories(chute_proto SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(chute_proto PUBLIC protobuf::libprotobuf)
