#include "app/vtk.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "core/files.hpp"
#include "core/text.hpp"
#include "core/error.hpp"

namespace liftopt::app {
namespace {

/// A DataArray element; `write` appends its ASCII values.
template <class Write>
void data_array(std::ostringstream& os, const char* type, const char* name, int components, Write write) {
  os << "        <DataArray type=\"" << type << "\"";
  if (name) os << " Name=\"" << name << "\"";
  if (components > 1) os << " NumberOfComponents=\"" << components << "\"";
  os << " format=\"ascii\">\n";
  write();
  os << "\n        </DataArray>\n";
}

std::string particles_vtp(const dem::Snapshot& s, const std::vector<std::string>& material_names) {
  std::ostringstream os;
  const auto F = [](double x) { return core::format_full(x); };  // 9 digits: a float reads back exactly
  const std::size_t n = s.particles.size();
  os << "<?xml version=\"1.0\"?>\n";
  os << "<!-- liftopt particle frame: t = " << F(s.time_s) << " s into the measured window, mill angle " << F(s.mill_angle_rad)
     << " rad; lab frame (x horizontal, y up, z mill axis), SI units.";
  for (std::size_t k = 0; k < material_names.size(); ++k) {
    std::string name = material_names[k];  // "--" may not appear inside an XML comment
    for (std::size_t at; (at = name.find("--")) != std::string::npos;) name.replace(at, 2, "- -");
    os << " material " << k << " = " << name << ";";
  }
  os << " -->\n";
  os << "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <PolyData>\n";
  os << "    <Piece NumberOfPoints=\"" << n << "\" NumberOfVerts=\"" << n
     << "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
  os << "      <PointData Scalars=\"speed_m_s\" Vectors=\"velocity_m_s\">\n";
  data_array(os, "Float32", "radius_m", 1, [&] {
    for (const auto& p : s.particles) os << F(p.radius_m) << ' ';
  });
  data_array(os, "Float32", "velocity_m_s", 3, [&] {
    for (const auto& p : s.particles) os << F(p.vx_m_s) << ' ' << F(p.vy_m_s) << ' ' << F(p.vz_m_s) << ' ';
  });
  data_array(os, "Float32", "speed_m_s", 1, [&] {
    for (const auto& p : s.particles)
      os << F(static_cast<float>(std::sqrt(double(p.vx_m_s) * p.vx_m_s + double(p.vy_m_s) * p.vy_m_s + double(p.vz_m_s) * p.vz_m_s))) << ' ';
  });
  data_array(os, "Float32", "angular_velocity_rad_s", 3, [&] {
    for (const auto& p : s.particles) os << F(p.wx_rad_s) << ' ' << F(p.wy_rad_s) << ' ' << F(p.wz_rad_s) << ' ';
  });
  data_array(os, "Int32", "material", 1, [&] {
    for (const auto& p : s.particles) os << p.material << ' ';
  });
  os << "      </PointData>\n      <Points>\n";
  data_array(os, "Float32", "position_m", 3, [&] {
    for (const auto& p : s.particles) os << F(p.x_m) << ' ' << F(p.y_m) << ' ' << F(p.z_m) << ' ';
  });
  os << "      </Points>\n      <Verts>\n";
  data_array(os, "Int64", "connectivity", 1, [&] {
    for (std::size_t i = 0; i < n; ++i) os << i << ' ';
  });
  data_array(os, "Int64", "offsets", 1, [&] {
    for (std::size_t i = 0; i < n; ++i) os << i + 1 << ' ';
  });
  os << "      </Verts>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
  return os.str();
}

std::string mill_vtp(const geometry::TriangleMesh& m, double angle_rad) {
  std::ostringstream os;
  const auto F = [](double x) { return core::format_full(x); };
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  os << "<?xml version=\"1.0\"?>\n<!-- liftopt mill surface (shell, lifters, lids) rotated by the mill angle " << F(angle_rad)
     << " rad about +z; lab frame, m -->\n";
  os << "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <PolyData>\n";
  os << "    <Piece NumberOfPoints=\"" << m.vertices.size() << "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\""
     << m.triangles.size() << "\">\n      <Points>\n";
  data_array(os, "Float32", "position_m", 3, [&] {
    for (const auto& v : m.vertices) os << F(c * v.x() - s * v.y()) << ' ' << F(s * v.x() + c * v.y()) << ' ' << F(v.z()) << ' ';
  });
  os << "      </Points>\n      <Polys>\n";
  data_array(os, "Int64", "connectivity", 1, [&] {
    for (const auto& t : m.triangles) os << t[0] << ' ' << t[1] << ' ' << t[2] << ' ';
  });
  data_array(os, "Int64", "offsets", 1, [&] {
    for (std::size_t i = 0; i < m.triangles.size(); ++i) os << 3 * (i + 1) << ' ';
  });
  os << "      </Polys>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
  return os.str();
}

}  // namespace

VtkSeries write_vtk_series(const std::string& dir, const std::vector<dem::Snapshot>& frames, double spinup_time_s,
                           const geometry::TriangleMesh& mill_surface, const std::vector<std::string>& material_names) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) throw core::InputError(dir + ": cannot create the VTK folder" + (ec ? ": " + ec.message() : ""));
  VtkSeries out;
  std::ostringstream pvd;
  pvd << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n";
  for (std::size_t k = 0; k < frames.size(); ++k) {
    char index[32];
    std::snprintf(index, sizeof index, "%03zu", k);
    const std::string particles = std::string("particles_") + index + ".vtp", mill = std::string("mill_") + index + ".vtp";
    core::write_file_atomically((fs::path(dir) / particles).string(), particles_vtp(frames[k], material_names));
    core::write_file_atomically((fs::path(dir) / mill).string(), mill_vtp(mill_surface, frames[k].mill_angle_rad));
    out.particle_files.push_back((fs::path(dir) / particles).string());
    out.mill_files.push_back((fs::path(dir) / mill).string());
    const double t = spinup_time_s + frames[k].time_s;
    pvd << "    <DataSet timestep=\"" << core::format_full(t) << "\" group=\"\" part=\"0\" file=\"" << particles << "\"/>\n";
    pvd << "    <DataSet timestep=\"" << core::format_full(t) << "\" group=\"\" part=\"1\" file=\"" << mill << "\"/>\n";
  }
  pvd << "  </Collection>\n</VTKFile>\n";
  out.collection_file = (fs::path(dir) / "liftopt.pvd").string();
  core::write_file_atomically(out.collection_file, pvd.str());
  return out;
}

}  // namespace liftopt::app
