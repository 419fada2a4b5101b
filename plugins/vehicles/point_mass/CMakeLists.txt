cavern_add_plugin(NAME point_mass KIND vehicle SOURCES plugin.cpp
                  INTERVAL_SOURCES point_mass_interval.cpp)
