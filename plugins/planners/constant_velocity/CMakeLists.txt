cavern_add_plugin(NAME constant_velocity KIND planner SOURCES plugin.cpp)
