#pragma once
#include <functional>
#include <string>

/// Shared drawing helpers of liftopt's pictures. cairo's own typedef, so cairo.h stays in the app .cpp files.
typedef struct _cairo cairo_t;

namespace liftopt::app {

/// Draws a picture of width_px x height_px with `draw` and writes it to `path`, PNG or SVG by the extension.
/// Atomic: drawn to a temporary file in the same folder, then renamed. Throws core::InputError for an unknown
/// extension, a missing folder or a failed write, naming the path.
void write_picture(const std::string& path, int width_px, int height_px, const std::function<void(cairo_t*)>& draw);

/// Throws core::InputError unless `path` ends in .png or .svg (call before a long run, so a typo costs nothing).
void check_picture_path(const std::string& path);

/// Text at (x, y) in device units; align_x/align_y in [0, 1] pick the anchor (0 = left/top, 0.5 = centre).
void draw_text(cairo_t* cr, double x, double y, const std::string& s, double size, double align_x = 0, double align_y = 0,
               bool vertical = false);

}  // namespace liftopt::app
