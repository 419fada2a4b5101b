cavern_add_plugin(NAME passthrough KIND filter SOURCES plugin.cpp)
