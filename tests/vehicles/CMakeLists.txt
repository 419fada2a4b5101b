# Vehicle and backup plugin tests: the model classes directly and the built libraries
# through dlopen. Sources that evaluate intervals or hold a RoundingGuard are
# INTERVAL_SOURCES (-frounding-math), as are the plugins' own interval instantiations.
set(_p ${PROJECT_SOURCE_DIR}/plugins)
cavern_add_test(NAME vehicles_test
  SOURCES quadrotor16_test.cpp point_mass_test.cpp params_test.cpp
  INTERVAL_SOURCES interval_dynamics_test.cpp stop_hover_test.cpp plugin_adapter_test.cpp
                   ${_p}/vehicles/quadrotor16/quadrotor16_interval.cpp
                   ${_p}/vehicles/point_mass/point_mass_interval.cpp
                   ${_p}/backups/stop_hover/stop_hover_interval.cpp
  LABELS vehicles)
