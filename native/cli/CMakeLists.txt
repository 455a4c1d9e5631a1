# Commands register themselves (see command.h); each file in commands/ is one command.
file(GLOB AUTODT_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/commands/*.cpp)
add_executable(autodt main.cpp command.cpp progress_display.cpp ${AUTODT_CLI_COMMANDS})
target_include_directories(autodt PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(autodt PRIVATE -Wall -Wextra)
target_link_libraries(autodt PRIVATE autodt_all nlohmann_json::nlohmann_json)
