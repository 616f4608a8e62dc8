#pragma once
// What ct_io.cpp (the readers) and ct_write.cpp (the writers) share about ITK; included by those two
// files only (ITK's headers stay out of every other translation unit).
#include <itkMacro.h>

#include <regex>
#include <sstream>
#include <string>

#include "imaging/ct_headers.h"

namespace pbpm::ctio {

// The informative part of an ITK exception: its last line, without "ITK ERROR: Class(0x..): "
// and library trace prefixes such as "[nrrd] ".
inline std::string itkMessage(const itk::ExceptionObject& e) {
  std::string last;
  std::istringstream lines(e.GetDescription());
  for (std::string l; std::getline(lines, l);)
    if (!trim(l).empty()) last = trim(l);
  static const std::regex prefix(R"(^(ITK ERROR: \w+\(0x[0-9a-fA-F]+\): |\[\w+\] )+)");
  return std::regex_replace(last, prefix, "");
}

}  // namespace pbpm::ctio
