# Every cli/*.cpp is part of the program; each subcommand registers itself (commands.hpp).
file(GLOB UMBRELLA_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(umbrella-fab ${UMBRELLA_CLI_SOURCES})
target_compile_definitions(umbrella-fab PRIVATE UMBRELLA_VERSION="${PROJECT_VERSION}")
target_link_libraries(umbrella-fab PRIVATE umbrella::core umbrella::io umbrella::design umbrella::simulate
                      umbrella::fab umbrella::studies CLI11::CLI11 spdlog::spdlog)
umbrella_set_warnings(umbrella-fab)
