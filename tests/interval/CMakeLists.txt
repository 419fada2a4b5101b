# Operation-level enclosure test of the SDK interval type (and proof that it catches the
# paper's non-enclosing policy). -frounding-math through INTERVAL_SOURCES.
cavern_add_test(NAME interval_test INTERVAL_SOURCES interval_ops_test.cpp LABELS interval)
