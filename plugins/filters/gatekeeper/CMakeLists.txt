cavern_add_plugin(NAME gatekeeper KIND filter SOURCES plugin.cpp gatekeeper.cpp ../backup/prediction.cpp)
