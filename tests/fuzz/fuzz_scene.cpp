// libFuzzer target: the bpm-run scene reader (solver/io/scene_toml.h) on arbitrary text. Bad input
// must end as InputError (exit 2 in bpm-run); any other exception, a crash, a hang or a sanitizer
// report is a finding. Run by scripts/fuzz.sh.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/error.h"
#include "solver/io/scene_toml.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    pbpm::RunConfig c = pbpm::parseSceneText(text, "fuzz.toml");
    if (!c.structure.used && !c.scene.particles.empty()) pbpm::resolveScene(c);
    (void)pbpm::resolvedSceneToml(c);
  } catch (const pbpm::InputError&) {
  }
  return 0;
}
