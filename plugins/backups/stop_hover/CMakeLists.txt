cavern_add_plugin(NAME stop_hover KIND backup SOURCES plugin.cpp
                  INTERVAL_SOURCES stop_hover_interval.cpp)
