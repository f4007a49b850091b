find_package(GTest REQUIRED)
include(GoogleTest)

# chute_test(name source...) builds one GoogleTest binary and registers its
# tests with ctest.
function(chute_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE chute_core GTest::gtest GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${CHUTE_WARNINGS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

chute_test(test_contact_params test_contact_params.cc)
chute_test(test_collisions test_collisions.cc)
chute_test(test_integration test_integration.cc)
chute_test(test_neighbor_list test_neighbor_list.cc)
chute_test(test_chute_builder test_chute_builder.cc)
