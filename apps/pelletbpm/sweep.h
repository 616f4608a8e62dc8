#pragma once
// pelletbpm's sweeps (docs/study.md): a sweep table's row applied to the study, and --aggregate,
// which collects the tasks' numbers into one CSV (and an SVG of one metric across the sweep).
#include <toml++/toml.h>

#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace pbpm::study {

// The fields of one CSV line, trimmed (no quoting).
std::vector<std::string> csvFields(const std::string& line);
// Sets the dotted key in t (tables made as needed) to value read as an integer, float, boolean or
// else string; `where` names the source in messages.
void setValue(toml::table& t, const std::string& dotted, const std::string& value, const std::string& where);

// Row `taskId` of the sweep table applied to the study `t`: study keys set in t, run.<name>.<key>
// columns returned per run for its scene. `suffix`: the task folder (task-<hash of the resolved
// study and row>); `taskJson`: the content of its task.json.
struct SweepTask {
  std::map<std::string, std::vector<std::pair<std::string, std::string>>> sceneOverrides;  // run -> (key, value)
  std::string folder, taskJson;
};
SweepTask applySweepRow(toml::table& t, const std::string& sweep, long taskId);

// Writes dir/aggregate.csv (and with metric and by, dir/aggregate.svg); returns the task count.
std::size_t aggregate(const std::filesystem::path& dir, const std::string& metric, const std::string& by);

}  // namespace pbpm::study
