# tf-pack: preprocesses terrain into packs, and inspects and verifies them.
find_package(CLI11 CONFIG REQUIRED)
add_executable(tf-pack tf_pack.cpp)
target_link_libraries(tf-pack PRIVATE terrain::prepare terrain::loader CLI11::CLI11
                      terrain::warnings)
