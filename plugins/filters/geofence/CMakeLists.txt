cavern_add_plugin(NAME geofence KIND filter SOURCES plugin.cpp)
