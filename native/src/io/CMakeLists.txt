autodt_library(autodt_io file_bytes.cpp json_text.cpp npy.cpp staged_output.cpp)
target_link_libraries(autodt_io PUBLIC autodt_core nlohmann_json::nlohmann_json)
