# Small pieces both front ends need and that know nothing of jobs or of
# gRPC: the SHA-256 of files (FetchResults' chunks, `chute fetch`'s checks,
# uploads, long results-directory names) and the loopback rule for tokens
# without TLS (chuted refuses them from the network, `chute` will not send
# them there).
find_package(OpenSSL REQUIRED)
add_library(chute_common STATIC
  loopback_address.cc
  sha256.cc
)
target_include_directories(chute_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(chute_common PUBLIC OpenSSL::Crypto)
target_compile_options(chute_common PRIVATE ${CHUTE_WARNINGS})
