cavern_add_plugin(NAME quadrotor16 KIND vehicle SOURCES plugin.cpp
                  INTERVAL_SOURCES quadrotor16_interval.cpp)
