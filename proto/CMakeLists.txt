# The protobuf messages, generated into one static library. Generated code
# is compiled without CHUTE_WARNINGS, and its include directory is SYSTEM so
# that our warnings do not fire on generated headers either.
add_library(chute_proto STATIC chute/v1/job_spec.proto)
protobuf_generate(TARGET chute_proto LANGUAGE cpp)
target_include_directories(chute_proto SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(chute_proto PUBLIC protobuf::libprotobuf)

# The service (messages and gRPC stubs) in its own library, so that the core
# and `chute run` do not need gRPC. The health protocol's client stubs come
# with it (chuted serves health through grpc++ itself).
find_package(gRPC CONFIG REQUIRED)
add_library(chute_grpc STATIC chute/v1/chute_service.proto grpc/health/v1/health.proto)
target_link_libraries(chute_grpc PUBLIC chute_proto gRPC::grpc++)
target_include_directories(chute_grpc SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET chute_grpc LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
protobuf_generate(TARGET chute_grpc LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
