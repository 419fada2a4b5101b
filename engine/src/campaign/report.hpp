// Aggregating a campaign folder into comparison.{md,csv,json} and gating on expectations.
#ifndef CAVERN_CAMPAIGN_REPORT_HPP
#define CAVERN_CAMPAIGN_REPORT_HPP

#include <map>
#include <string>
#include <vector>

#include "campaign/campaign.hpp"

namespace cavern {

struct Stats {
  int count = 0;
  double mean = 0, std = 0, min = 0, max = 0;
};

struct RunRecord {
  const CampaignRun* run = nullptr;
  std::string status;  // "ok", "failed" or "missing"
  std::string reason;
  Json summary;  // as written by the run (null unless ok)
};

struct ReportRow {
  std::string scenario, variant;
  int runs = 0, ok = 0, failed = 0, missing = 0, collided = 0;
  double collision_p_upper95 = 1.0;
  std::map<std::string, Stats> metrics;  // over the ok runs; absent when no run has a value
};

struct Report {
  Campaign campaign;
  std::vector<RunRecord> runs;
  std::vector<ReportRow> rows;  // scenario-major, variants in campaign order
  std::string markdown;
  std::string csv;
  Json json;  // machine-independent: no timing values, so --jobs cannot change it
};

// The summary metrics aggregated per (scenario, variant), in table order.
const std::vector<std::string>& report_metrics();

Report aggregate(const Campaign& c, const std::string& out_dir);
void write_report(const Report& r, const std::string& out_dir);

// Returns one line per violated expectation (empty when all hold). Throws InputError for a
// malformed expectations file.
std::vector<std::string> check_expectations(const Report& r, const std::string& file);
// Writes the measured means into the file's "recorded" section (keeping its rules).
void record_expectations(const Report& r, const std::string& file);

}  // namespace cavern

#endif
