cavern_add_plugin(NAME waypoints KIND planner SOURCES plugin.cpp)
