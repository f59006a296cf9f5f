# tf-pack: preprocesses terrain into packs, and inspects and verifies them.
add_executable(tf-pack tf_pack.cpp)
target_link_libraries(tf-pack PRIVATE terrain::prepare terrain::loader terrain::warnings)
