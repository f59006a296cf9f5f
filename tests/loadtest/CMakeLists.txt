add_executable(load_tests load_units_test.cpp)
target_link_libraries(load_tests PRIVATE terrain_load GTest::gtest_main terrain::warnings)
gtest_discover_tests(load_tests DISCOVERY_TIMEOUT 60)

# A short load run through real servers: every answer once, in order, heights right (no timings).
add_test(NAME loadtest.short_run_answers_everything_once_in_order_with_right_heights
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/short_load_run.sh $<TARGET_FILE:tf-server>
                 $<TARGET_FILE:tf-pack> $<TARGET_FILE:tf-load>
                 ${PROJECT_SOURCE_DIR}/data/default_terrain.asc)
set_tests_properties(loadtest.short_run_answers_everything_once_in_order_with_right_heights
                     PROPERTIES TIMEOUT 180)
add_test(NAME loadtest.script_help
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/loadtest.py --help)

# scripts/scaleout-check --short: two replicas behind nginx, one killed with SIGKILL mid-run; no
# answer lost, duplicated or out of order, heights right (correctness only, no timings).
add_test(NAME scaleout.short_run_survives_a_killed_replica
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/scaleout_check.py --short
                 --build-dir ${CMAKE_BINARY_DIR} --out ${CMAKE_CURRENT_BINARY_DIR}/scaleout-short)
set_tests_properties(scaleout.short_run_survives_a_killed_replica PROPERTIES TIMEOUT 240)
# The same with edits every 0.5 s shared through a redis-server (--edit-feed): three replicas,
# one killed and restarted, another then killed for good; the live ones agree on the version and
# the heights, and no stream sees an older version after a failover.
add_test(NAME scaleout.edits_across_replicas_agree_after_kills
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/scaleout_check.py --short
                 --edit-every 0.5 --build-dir ${CMAKE_BINARY_DIR}
                 --out ${CMAKE_CURRENT_BINARY_DIR}/scaleout-edits-short)
set_tests_properties(scaleout.edits_across_replicas_agree_after_kills PROPERTIES TIMEOUT 240)

# scripts/soak --quick: the soak's shape for 20 s, streams reopened and entities replaced all the
# while; every answer once, in order, heights right (the memory verdict needs the full run).
add_test(NAME soak.quick_run_with_churn_answers_everything_once_in_order
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/soak.py --quick
                 --dem ${PROJECT_SOURCE_DIR}/data/default_terrain.asc
                 --build-dir ${CMAKE_BINARY_DIR} --out ${CMAKE_CURRENT_BINARY_DIR}/soak-quick)
set_tests_properties(soak.quick_run_with_churn_answers_everything_once_in_order
                     PROPERTIES TIMEOUT 240)

# scripts/edit-kill-loop --short: tf-server killed with SIGKILL 5 times while a client edits its
# terrain; every answered edit in the replayed terrain, applied once, the log never damaged.
add_test(NAME edits.kill_loop_loses_no_answered_edit
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/edit_kill_loop.py --short
                 --build-dir ${CMAKE_BINARY_DIR} --out ${CMAKE_CURRENT_BINARY_DIR}/edit-kill-loop)
set_tests_properties(edits.kill_loop_loses_no_answered_edit PROPERTIES TIMEOUT 180)
# The same for a replica on an edit feed (a redis-server the script starts): a kill between the
# feed taking an edit and the replica's log is caught up from the feed after the restart.
add_test(NAME edits.kill_loop_on_a_feed_loses_no_answered_edit
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/edit_kill_loop.py --short --edit-feed
                 --build-dir ${CMAKE_BINARY_DIR} --out ${CMAKE_CURRENT_BINARY_DIR}/edit-kill-loop-feed)
set_tests_properties(edits.kill_loop_on_a_feed_loses_no_answered_edit PROPERTIES TIMEOUT 180)
