// Thin adapter: the `backup` filter plugin. Algorithm and params: backup_filter.hpp.
#include "backup_filter.hpp"

CAVERN_REGISTER_PLUGIN(CAVERN_KIND_FILTER, cavern::filters::BackupFilter, "backup", "1.0.0",
                       "backup-trajectory safety filter (Singletary et al. 2020, Eq. 9, 22, 23), "
                       "nominal or interval-robust, paper or discrete-time-sound law")
