cavern_add_plugin(NAME cbf_qp KIND filter SOURCES plugin.cpp cbf_qp.cpp)
