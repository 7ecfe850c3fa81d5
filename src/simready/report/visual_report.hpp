// `convert --report-dir DIR`: a visual report people can look at. DIR/index.html shows the
// figures of the --report JSON as tables, and PNG images made here by the software rasterizer:
// per part, the source and the output rendered with the model's texture (or a checker) through
// their UVs, the output coloured by UV error with its UV seams drawn, the output coloured by its
// distance to the source, and the output's UV layout coloured by texel error and by UV density.
#pragma once

#include "simready/pipeline/convert.hpp"

#include <string>

namespace simready::report {

struct VisualReportOptions {
  int view_size = 340;    ///< pixels, each 3D view (square)
  int uv_size = 560;      ///< pixels, each UV layout (square)
  int supersampling = 2;  ///< rendered at this multiple, then box-filtered down
  std::string input;      ///< shown in the title
  std::string output;     ///< shown in the title
  std::string texture;    ///< image for materials without a texture of their own (else a checker)
};

/// Creates \p dir when missing and checks that a file can be written into it, so a bad
/// --report-dir fails before a long conversion rather than after.
/// \throw InputError naming the folder
void prepare_report_dir(const std::string& dir);

/// Writes DIR/index.html and DIR/images/*.png for \p result of converting \p source; index.html
/// is written last and atomically, so it never references a missing image.
/// \pre result.figures covers result.output (as pipeline::convert makes it)
/// \throw InputError when a file cannot be written
/// \return the number of images written
int write_visual_report(const std::string& dir, const Mesh& source, const pipeline::ConvertResult& result,
                        const VisualReportOptions& options = {});

}  // namespace simready::report
