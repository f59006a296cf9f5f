add_executable(pack_tests ${CMAKE_CURRENT_SOURCE_DIR}/pack_test.cpp
                          ${CMAKE_CURRENT_SOURCE_DIR}/pack_values_test.cpp
                          ${CMAKE_CURRENT_SOURCE_DIR}/pack_test_support.cpp
                          ${CMAKE_CURRENT_SOURCE_DIR}/prepare_hygiene_test.cpp)
# The support code edits packs behind the writer's back through the format's internals.
target_include_directories(pack_tests PRIVATE ${PROJECT_SOURCE_DIR}/loader/pack/src)
target_link_libraries(pack_tests PRIVATE terrain_testing terrain::prepare terrain::loader
                      GTest::gtest_main terrain::warnings)
target_compile_options(pack_tests PRIVATE -ffp-contract=off)
# A timeout, so that an open that blocks (a FIFO in a pack) fails instead of hanging the suite.
gtest_discover_tests(pack_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# tf-pack on the bundled terrain: build, info, verify; bad input exits non-zero with a message.
set(TF_PACK_OUT ${CMAKE_CURRENT_BINARY_DIR}/bundled.pack)
add_test(NAME tf_pack.build_bundled COMMAND tf-pack build ${PROJECT_SOURCE_DIR}/data/default_terrain.asc -o ${TF_PACK_OUT})
add_test(NAME tf_pack.info_bundled COMMAND tf-pack info ${TF_PACK_OUT})
add_test(NAME tf_pack.verify_bundled COMMAND tf-pack verify ${TF_PACK_OUT})
set_tests_properties(tf_pack.info_bundled tf_pack.verify_bundled PROPERTIES DEPENDS tf_pack.build_bundled)
set_tests_properties(tf_pack.info_bundled PROPERTIES
                     PASS_REGULAR_EXPRESSION "layout      grid.*checksums   ok \\(the grid\\)")
# The mesh layout on request.
add_test(NAME tf_pack.build_bundled_mesh COMMAND tf-pack build ${PROJECT_SOURCE_DIR}/data/default_terrain.asc -o ${TF_PACK_OUT}-mesh --layout mesh)
add_test(NAME tf_pack.info_bundled_mesh COMMAND tf-pack info ${TF_PACK_OUT}-mesh)
set_tests_properties(tf_pack.info_bundled_mesh PROPERTIES DEPENDS tf_pack.build_bundled_mesh
                     PASS_REGULAR_EXPRESSION "layout      mesh.*checksums   ok \\(every shard")
add_test(NAME tf_pack.missing_input_fails
         COMMAND ${CMAKE_COMMAND} -DEXIT_CODE=1 "-DMESSAGE=missing.tif: not LandXML" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake -- $<TARGET_FILE:tf-pack> build missing.tif -o ${CMAKE_CURRENT_BINARY_DIR}/x.pack)
add_test(NAME tf_pack.info_of_no_pack_fails
         COMMAND ${CMAKE_COMMAND} -DEXIT_CODE=1 "-DMESSAGE=no manifest: not a terrain pack" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake -- $<TARGET_FILE:tf-pack> info ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME tf_pack.unknown_command_fails
         COMMAND ${CMAKE_COMMAND} -DEXIT_CODE=2 "-DMESSAGE=unknown command .frobnicate." -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake -- $<TARGET_FILE:tf-pack> frobnicate)

# tf-pack as a user runs it (exit codes, options, escaped messages, FIFOs), through timeout(1).
add_executable(tf_pack_tests ${CMAKE_CURRENT_SOURCE_DIR}/tf_pack_test.cpp)
target_link_libraries(tf_pack_tests PRIVATE terrain_testing GTest::gtest_main terrain::warnings)
target_compile_definitions(tf_pack_tests PRIVATE TF_PACK="$<TARGET_FILE:tf-pack>")
add_dependencies(tf_pack_tests tf-pack)
gtest_discover_tests(tf_pack_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# Mosaics of real DEM tiles cut by GDAL, against the uncut DEM's terrain.
add_executable(mosaic_tests ${CMAKE_CURRENT_SOURCE_DIR}/mosaic_test.cpp)
target_link_libraries(mosaic_tests PRIVATE terrain_testing terrain::prepare terrain::loader terrain::baseline
                      GDAL::GDAL GTest::gtest_main terrain::warnings)
target_compile_definitions(mosaic_tests PRIVATE TF_PACK="$<TARGET_FILE:tf-pack>")
add_dependencies(mosaic_tests tf-pack)
gtest_discover_tests(mosaic_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
