# The client library against in-process tf-servers on loopback ports (answers checked against the
# brute-force oracle, a server restart mid-run), tf-client against a real tf-server process, and
# the installed package building an outside project.
add_executable(client_tests
  client_test_support.cpp
  follower_test.cpp
  retry_policy_test.cpp
  terrain_client_test.cpp
)
target_link_libraries(client_tests PRIVATE terrain_testing terrain_server terrain::client
                      terrain::baseline GTest::gtest_main terrain::warnings)
target_compile_definitions(client_tests PRIVATE
  TERRAIN_RETRY_CASES="${CMAKE_CURRENT_SOURCE_DIR}/retry_cases.txt")
gtest_discover_tests(client_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

add_test(NAME client.tf_client_help_runs COMMAND tf-client --help)
add_test(NAME client.tf_client_rejects_unknown_arguments
         COMMAND ${CMAKE_COMMAND} -DEXIT_CODE=2 "-DMESSAGE=A subcommand is required" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake -- $<TARGET_FILE:tf-client> --bogus)
# info, health, query (arguments, CSV, stdin), sample and follow against a tf-server process; bad
# input and an unreachable server exit with their codes and a one-line message.
add_test(NAME client.tf_client_against_a_tf_server
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tf_client_cli.sh $<TARGET_FILE:tf-server>
                 $<TARGET_FILE:tf-client>)
set_tests_properties(client.tf_client_against_a_tf_server PROPERTIES TIMEOUT 90)
add_test(NAME client.tf_client_unreachable_server_exits_1
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tf_client_unreachable.sh $<TARGET_FILE:tf-client>)
set_tests_properties(client.tf_client_unreachable_server_exits_1 PROPERTIES TIMEOUT 30)

# cmake --install into a temporary prefix, then find_package(terrain_client) from an outside
# project (tests/client/consumer) that builds and runs against it. A sanitizer build installs
# instrumented libraries, so the consumer links the same runtime.
set(consumer_sanitizer "")
if(TERRAIN_SANITIZE)
  set(consumer_sanitizer "-fsanitize=address,undefined")
elseif(TERRAIN_TSAN)
  set(consumer_sanitizer "-fsanitize=thread")
endif()
add_test(NAME client.installed_package_builds_a_consumer
         COMMAND ${CMAKE_COMMAND}
                 -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/installed_package
                 -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
                 -DGENERATOR=${CMAKE_GENERATOR}
                 -DSANITIZER_FLAGS=${consumer_sanitizer}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
set_tests_properties(client.installed_package_builds_a_consumer PROPERTIES TIMEOUT 300)
