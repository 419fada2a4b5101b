set(_f ${PROJECT_SOURCE_DIR}/plugins/filters)
set(_v ${PROJECT_SOURCE_DIR}/plugins/vehicles)
set(_b ${PROJECT_SOURCE_DIR}/plugins/backups)
set(_filter_srcs ${_f}/backup/backup_filter.cpp ${_f}/backup/prediction.cpp ${_f}/cbf_qp/cbf_qp.cpp
    ${_f}/gatekeeper/gatekeeper.cpp)
set(_interval_srcs ${_f}/backup/interval_flow.cpp ${_v}/quadrotor16/quadrotor16_interval.cpp
    ${_v}/point_mass/point_mass_interval.cpp ${_b}/stop_hover/stop_hover_interval.cpp)

cavern_add_test(NAME filters_test
  SOURCES interval_flow_test.cpp blend_test.cpp geofence_test.cpp cbf_qp_test.cpp
          closed_loop_test.cpp sampled_tube_test.cpp ${_filter_srcs}
  INTERVAL_SOURCES interval_component_test.cpp ${_interval_srcs}
  LABELS filters)

# CPU per call of the filters (cavern bench filters runs this).
if(benchmark_FOUND)
  add_executable(cavern_bench_filters bench_filters.cpp ${_filter_srcs} ${_interval_srcs})
  cavern_interval_sources(${_interval_srcs})
  target_link_libraries(cavern_bench_filters PRIVATE cavern_engine cavern_sdk cavern_warnings benchmark::benchmark
                        nanoflann::nanoflann)
  target_include_directories(cavern_bench_filters PRIVATE ${PROJECT_SOURCE_DIR}/tests
                             ${PROJECT_SOURCE_DIR}/plugins)
  set_target_properties(cavern_bench_filters PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()
