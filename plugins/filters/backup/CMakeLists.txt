cavern_add_plugin(NAME backup KIND filter SOURCES plugin.cpp backup_filter.cpp prediction.cpp
                  INTERVAL_SOURCES interval_flow.cpp)
