# The project's own sample targets: `make_samples` regenerates samples/targets/*.obj.
add_executable(make_samples make_samples.cpp)
target_link_libraries(make_samples PRIVATE umbrella::design umbrella::io)
target_compile_definitions(make_samples PRIVATE UMBRELLA_SAMPLES_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
umbrella_set_warnings(make_samples)
