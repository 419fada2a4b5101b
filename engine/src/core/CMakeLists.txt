target_sources(cavern_engine PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} / errors.cpp)
