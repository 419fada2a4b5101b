target_sources(cavern_engine PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} /
               campaign.cpp ${CMAKE_CURRENT_SOURCE_DIR} / report.cpp)
