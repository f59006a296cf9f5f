# What the server tests share: small terrains, in-process servers, channels, certificates.
find_package(nlohmann_json CONFIG REQUIRED)
add_library(terrain_server_testing STATIC server_test_support.cpp)
target_include_directories(terrain_server_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(terrain_server_testing PUBLIC terrain_testing terrain_server terrain::client
                      PRIVATE terrain::warnings)
target_compile_definitions(terrain_server_testing PRIVATE
  TERRAIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The server in-process on a loopback port, called through the generated stubs on a real channel.
add_executable(server_tests server_test.cpp metrics_test.cpp rpc_metrics_test.cpp
               security_test.cpp limits_test.cpp protocol_test.cpp columns_test.cpp
               serving_modes_test.cpp)
target_link_libraries(server_tests PRIVATE terrain_server_testing terrain_proto
                      terrain::baseline GTest::gtest_main nlohmann_json::nlohmann_json
                      terrain::warnings)
# The Grafana dashboard whose metrics DashboardTest looks for on a live server.
target_compile_definitions(server_tests PRIVATE
  TERRAIN_DASHBOARD="${PROJECT_SOURCE_DIR}/docker/grafana/terrain-follow.json")
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

add_test(NAME server.help_runs COMMAND tf-server --help)
add_test(NAME server.rejects_unknown_arguments
         COMMAND ${CMAKE_COMMAND} -DEXIT_CODE=2 "-DMESSAGE=argument was not expected: --bogus" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake -- $<TARGET_FILE:tf-server> --bogus)
add_test(NAME server.rejects_an_http_address_without_a_port
         COMMAND ${CMAKE_COMMAND} -DEXIT_CODE=2 "-DMESSAGE=--http-listen .localhost. is not host:port" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake -- $<TARGET_FILE:tf-server> --http-listen localhost)
add_test(NAME server.rejects_an_unknown_locator
         COMMAND ${CMAKE_COMMAND} -DEXIT_CODE=2 "-DMESSAGE=unknown locator .nope." -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake -- $<TARGET_FILE:tf-server> --locator nope)
add_test(NAME server.sigterm_shuts_down_cleanly
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/sigterm_drains.sh $<TARGET_FILE:tf-server>)
set_tests_properties(server.sigterm_shuts_down_cleanly PROPERTIES TIMEOUT 60)
add_test(NAME server.sighup_reloads_the_catalogue
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/sighup_reloads.sh $<TARGET_FILE:tf-server>
                 $<TARGET_FILE:tf-pack> ${PROJECT_SOURCE_DIR}/data/default_terrain.asc)
set_tests_properties(server.sighup_reloads_the_catalogue PROPERTIES TIMEOUT 60)
add_test(NAME server.cpus_pins_every_thread
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cpus_pins_threads.sh $<TARGET_FILE:tf-server>)
set_tests_properties(server.cpus_pins_every_thread PROPERTIES TIMEOUT 60)
add_test(NAME server.polled_queues_start_no_callback_threads
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/polled_threads.sh $<TARGET_FILE:tf-server>)
set_tests_properties(server.polled_queues_start_no_callback_threads PROPERTIES TIMEOUT 60)

# Bodies (EntityUpdate.footprint) through FollowStream, against the core's Body and the oracle.
add_executable(body_serving_tests body_serving_test.cpp)
target_link_libraries(body_serving_tests PRIVATE terrain_server_testing terrain_proto
                      GTest::gtest_main terrain::warnings)
gtest_discover_tests(body_serving_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# Live edits through a real server on a pack: answers, versions, hints, the log's replay.
add_executable(edit_serving_tests edit_serving_test.cpp)
target_link_libraries(edit_serving_tests PRIVATE terrain_server_testing terrain_proto
                      terrain::prepare terrain::pack GTest::gtest_main terrain::warnings)
gtest_discover_tests(edit_serving_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# Edits across replicas: in-process replicas sharing a redis-server the test starts.
add_executable(edit_feed_tests edit_feed_test.cpp)
target_link_libraries(edit_feed_tests PRIVATE terrain_server_testing terrain_proto terrain::client
                      terrain::prepare terrain::pack GTest::gtest_main terrain::warnings)
gtest_discover_tests(edit_feed_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# More integration tests: a real DEM pack against the oracle, reflection, SIGTERM draining a real
# tf-server process, idle session expiry, SamplePath stopping at a blocked strip.
add_executable(server_more_tests server_more_test.cpp)
target_link_libraries(server_more_tests PRIVATE terrain_server_testing terrain_proto
                      terrain::baseline terrain::prepare terrain::pack GTest::gtest_main
                      terrain::warnings)
target_compile_definitions(server_more_tests PRIVATE TF_SERVER_BINARY="$<TARGET_FILE:tf-server>")
add_dependencies(server_more_tests tf-server)
gtest_discover_tests(server_more_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# Frames on real terrain (PROJ through the server's handlers) against GDAL's own transformations,
# the brute-force oracle and a GDAL warp to UTM.
add_executable(frame_tests frame_test.cpp)
target_link_libraries(frame_tests PRIVATE terrain_server_testing terrain_proto terrain::prepare
                      terrain::baseline GDAL::GDAL GTest::gtest_main terrain::warnings)
gtest_discover_tests(frame_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# A raster served from a grid-layout pack against its mesh-layout pack, over the wire.
add_executable(grid_layout_serving_tests grid_layout_serving_test.cpp)
target_link_libraries(grid_layout_serving_tests PRIVATE terrain_server_testing terrain_proto
                      terrain::prepare terrain::pack GTest::gtest_main terrain::warnings)
gtest_discover_tests(grid_layout_serving_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 180)

# Many datasets in one server, fallback across them, and reloads under load (real DEM packs).
add_executable(catalogue_tests catalogue_test.cpp)
target_link_libraries(catalogue_tests PRIVATE terrain_server_testing terrain_proto
                      terrain::prepare terrain::pack terrain::baseline GDAL::GDAL
                      GTest::gtest_main terrain::warnings)
gtest_discover_tests(catalogue_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 180)

# The OpenTopoData-compatible HTTP API: its answers on real DEM packs and the endpoint itself.
add_executable(http_api_tests http_api_test.cpp)
target_link_libraries(http_api_tests PRIVATE terrain_server_testing terrain_proto terrain::prepare
                      terrain::pack GDAL::GDAL nlohmann_json::nlohmann_json GTest::gtest_main
                      terrain::warnings)
gtest_discover_tests(http_api_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
