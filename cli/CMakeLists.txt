add_executable(umbrella-fab main.cpp import_reference.cpp)
target_compile_definitions(umbrella-fab PRIVATE UMBRELLA_VERSION="${PROJECT_VERSION}")
target_link_libraries(umbrella-fab PRIVATE umbrella::core umbrella::io umbrella::design umbrella::simulate
                      umbrella::fab CLI11::CLI11 spdlog::spdlog)
umbrella_set_warnings(umbrella-fab)
