#pragma once
// Pieces of porecompare's self-contained HTML report (no external files, no scripts): line plots
// as inline SVG and images as embedded PNG (stored-deflate PNG written here: CRC-32 and Adler-32,
// no zlib), base64 in data: URLs.
#include <cstdint>
#include <string>
#include <vector>

namespace pbpm::report {

struct Series {
  std::string label, colour;         // colour: any SVG colour ("#1f77b4")
  std::vector<double> x, y;          // NaN y: a gap
};

// A line plot of width x height pixels with axes, ticks, labels and a legend.
std::string svgPlot(const std::vector<Series>& series, const std::string& title, const std::string& xLabel,
                    const std::string& yLabel, int width = 520, int height = 300);

// RGB image (row-major, 3 bytes per pixel, top row first) -> PNG bytes.
std::vector<std::uint8_t> png(const std::vector<std::uint8_t>& rgb, int width, int height);
std::string base64(const std::vector<std::uint8_t>& bytes);
// <img> with the PNG inline.
std::string pngImg(const std::vector<std::uint8_t>& rgb, int width, int height, const std::string& alt);

std::string escape(const std::string& text);  // HTML text

}  // namespace pbpm::report
