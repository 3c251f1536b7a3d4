#include "app/canvas.hpp"

#include <cairo-svg.h>
#include <cairo.h>
#include <cmath>
#include <filesystem>
#include <unistd.h>

#include "core/error.hpp"

namespace liftopt::app {

void draw_text(cairo_t* cr, double x, double y, const std::string& s, double size, double align_x, double align_y, bool vertical) {
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_save(cr);
  cairo_translate(cr, x, y);
  if (vertical) cairo_rotate(cr, -M_PI / 2);
  cairo_move_to(cr, -align_x * e.width - e.x_bearing, -align_y * e.height - e.y_bearing);
  cairo_show_text(cr, s.c_str());
  cairo_restore(cr);
}

void check_picture_path(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext != ".png" && ext != ".svg") throw core::InputError(path + ": unknown picture type '" + ext + "' (allowed: .png, .svg)");
}

void write_picture(const std::string& path, int width_px, int height_px, const std::function<void(cairo_t*)>& draw) {
  namespace fs = std::filesystem;
  check_picture_path(path);
  const std::string ext = fs::path(path).extension().string();
  const fs::path dir = fs::path(path).has_parent_path() ? fs::path(path).parent_path() : fs::path(".");
  if (!fs::is_directory(dir)) throw core::InputError(path + ": cannot write: folder " + dir.string() + " does not exist");
  const std::string temp = (dir / ("." + fs::path(path).filename().string() + ".tmp" + std::to_string(::getpid()) + ext)).string();
  cairo_surface_t* surface = ext == ".svg" ? cairo_svg_surface_create(temp.c_str(), width_px, height_px)
                                           : cairo_image_surface_create(CAIRO_FORMAT_RGB24, width_px, height_px);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  draw(cr);
  cairo_status_t status = cairo_status(cr);
  cairo_destroy(cr);
  if (status == CAIRO_STATUS_SUCCESS && ext == ".png") status = cairo_surface_write_to_png(surface, temp.c_str());
  cairo_surface_finish(surface);
  if (status == CAIRO_STATUS_SUCCESS) status = cairo_surface_status(surface);
  cairo_surface_destroy(surface);
  std::error_code ec;
  if (status != CAIRO_STATUS_SUCCESS) {
    fs::remove(temp, ec);
    throw core::InputError(path + ": cannot write the picture: " + cairo_status_to_string(status));
  }
  fs::rename(temp, path, ec);
  if (ec) {
    fs::remove(temp, ec);
    throw core::InputError(path + ": cannot write: " + ec.message());
  }
}

}  // namespace liftopt::app
