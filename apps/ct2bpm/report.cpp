#include "apps/ct2bpm/report.h"

#include <cstdio>

#include "apps/ct2bpm/commands.h"
#include "common/atomic_file.h"
#include "common/error.h"

namespace pbpm::app {

void emitReport(const Json& j, const std::string& path) {
  const std::string text = j.dump(2) + "\n";
  if (!gGlobal.quiet) std::fputs(text.c_str(), stdout);
  if (path.empty()) return;
  requireWritableParent(path, "JSON report");
  writeFileAtomically(path, text);
}

}  // namespace pbpm::app
