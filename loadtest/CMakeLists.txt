# terrain_load: the load generator behind tf-load (walkers, latency histogram, one run's report).
find_package(CLI11 CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)

add_library(terrain_load STATIC height_checker.cpp latency_histogram.cpp load_editor.cpp load_run.cpp
            load_report_format.cpp)
target_include_directories(terrain_load PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(terrain_load PUBLIC terrain::client terrain::core terrain::tools terrain::pack
                      PRIVATE spdlog::spdlog nlohmann_json::nlohmann_json terrain::warnings)

add_executable(tf-load tf_load.cpp)
find_package(absl CONFIG REQUIRED)
target_link_libraries(tf-load PRIVATE terrain_load terrain::tools_connection CLI11::CLI11 absl::synchronization
                      terrain::warnings)
