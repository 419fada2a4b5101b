// Head-to-head campaigns (DESIGN.md §Campaigns): scenarios x variants x seeds, each run in its
// own child process, aggregated into comparison.{md,csv,json}.
#ifndef CAVERN_CAMPAIGN_CAMPAIGN_HPP
#define CAVERN_CAMPAIGN_CAMPAIGN_HPP

#include <string>
#include <vector>

#include "core/json_io.hpp"

namespace cavern {

struct CampaignRun {
  size_t index = 0;           // position in the campaign's canonical order
  std::string scenario_file;  // absolute
  std::string scenario;       // scenario name (from the file)
  std::string variant;
  Json patch;  // RFC 7386 merge patch of the variant
  int seed = 1;
  std::string rel_dir() const;  // runs/<scenario>/<variant>/seed-<n>
};

struct Campaign {
  std::string file;
  std::string name;
  double timeout_s = 900;
  std::vector<CampaignRun> runs;  // scenario-major, then variant (file order), then seed
};

// Reads and validates a campaign file; each variant is checked against each scenario
// (the patched scenario must validate). Throws InputError.
Campaign load_campaign(const std::string& path);

struct CompareOptions {
  std::string out_dir;  // default: runs/compare-<campaign name>
  int jobs = 0;         // 0 = cores
  int shard_index = 1;  // 1-based
  int shard_count = 1;
  bool progress = true;
  std::string check_file;   // expectations to gate on (exit 1 when violated)
  std::string record_file;  // write the measured values as new expectations' "recorded"
};

// Runs what is not finished yet, then aggregates. Returns the process exit code:
// 0, or 1 when a --check expectation failed.
int run_campaign(const Campaign& c, const CompareOptions& opt);

// Merges shard folders into out_dir and aggregates; same exit-code rule.
int merge_campaigns(const std::vector<std::string>& dirs, const CompareOptions& opt);

// The exact one-sided upper confidence bound on a binomial probability (Clopper-Pearson):
// the p with P(X <= k | n, p) = 1 - conf.
double clopper_pearson_upper(int k, int n, double conf = 0.95);

}  // namespace cavern

#endif  // CAVERN_CAMPAIGN_CAMPAIGN_HPP
