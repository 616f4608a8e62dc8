# analysis/: the library of porecompare (DESIGN.md layout). pbpm_fragments is header-only and
# dependency-free, so bpm-run's result writers use it as well.
add_library(pbpm_fragments INTERFACE)
target_include_directories(pbpm_fragments INTERFACE ${PROJECT_SOURCE_DIR})
