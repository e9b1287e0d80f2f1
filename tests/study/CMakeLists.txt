frdac_add_test(test_study SOURCES test_study.cpp DEPS frdac::study TIMEOUT 900)
# `frdac track` against the in-process study tracker: runs the frdac executable (argv, no shell).
frdac_add_test(test_track_cli SOURCES test_track_cli.cpp DEPS frdac::study TIMEOUT 600)
target_compile_definitions(test_track_cli PRIVATE FRDAC_CLI="$<TARGET_FILE:frdac>")
add_dependencies(test_track_cli frdac)
frdac_add_test(test_config_mapping SOURCES test_config_mapping.cpp DEPS frdac::study)
