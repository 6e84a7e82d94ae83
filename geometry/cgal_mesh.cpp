// The only translation unit that includes CGAL (its headers cost ~40 s per TU): mesh file IO, convex hulls,
// mesh inspection, and TriMesh <-> Surface_mesh conversion.
#include "geometry/cgal_mesh.h"

#include <cstdio>

#include <CGAL/IO/OBJ.h>
#include <CGAL/IO/OFF.h>
#include <CGAL/IO/OFF/File_header_OFF.h>
#include <CGAL/IO/OFF/File_header_extended_OFF.h>
#include <CGAL/IO/PLY.h>
#include <CGAL/IO/STL.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/boost/graph/helpers.h>
#include <CGAL/convex_hull_3.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <numeric>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "core/bounds.h"
#include "core/error.h"
#include "core/file_io.h"
#include "geometry/mesh_io.h"

namespace wts {
namespace PMP = CGAL::Polygon_mesh_processing;
namespace {

using Polygon = std::vector<std::size_t>;
using Triangle = std::array<std::size_t, 3>;

enum class MeshFormat { Obj, Off, Ply, Stl };

// Format from the file extension, case-insensitive; false when unknown.
bool FormatOf(const std::filesystem::path& file, MeshFormat* format) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".obj")
    *format = MeshFormat::Obj;
  else if (ext == ".off")
    *format = MeshFormat::Off;
  else if (ext == ".ply")
    *format = MeshFormat::Ply;
  else if (ext == ".stl")
    *format = MeshFormat::Stl;
  else
    return false;
  return true;
}

const char* FormatName(MeshFormat format) {
  switch (format) {
    case MeshFormat::Obj:
      return "OBJ";
    case MeshFormat::Off:
      return "OFF";
    case MeshFormat::Ply:
      return "PLY";
    case MeshFormat::Stl:
      return "STL";
  }
  return "?";
}

MeshFormat FormatOrThrow(const std::filesystem::path& file) {
  MeshFormat format;
  if (!FormatOf(file, &format)) {
    throw InputError(file.string() + ": unknown mesh extension \"" + file.extension().string() +
                     "\" (expected .obj .off .ply .stl)");
  }
  return format;
}

// One line for an exception message: CGAL's messages can span lines.
std::string OneLine(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\r', ' ');
  return s;
}

std::vector<CgalPoint> ToPoints(const Eigen::Matrix3Xd& V) {
  std::vector<CgalPoint> points;
  points.reserve(static_cast<size_t>(V.cols()));
  for (Eigen::Index i = 0; i < V.cols(); ++i) points.emplace_back(V(0, i), V(1, i), V(2, i));
  return points;
}

std::vector<Triangle> ToTriangles(const Eigen::Matrix3Xi& F) {
  std::vector<Triangle> triangles(static_cast<size_t>(F.cols()));
  for (Eigen::Index f = 0; f < F.cols(); ++f) {
    triangles[f] = {static_cast<size_t>(F(0, f)), static_cast<size_t>(F(1, f)), static_cast<size_t>(F(2, f))};
  }
  return triangles;
}

// A polygon's triangles, as positions in its ring of vertices, oriented as the ring. CGAL's hole-filling
// triangulation of the closed polyline for up to 16 vertices: a dynamic programme over the polygon's own
// vertices that skips degenerate triangles (PMP::triangulate_faces's constrained Delaunay triangulation in a
// projection plane looped on, and crashed on, near-degenerate faces the fuzz targets made). A fan for larger
// polygons (caps of round objects: convex, where a fan is exact) and when no triangulation without
// degenerate triangles exists.
std::vector<std::array<int, 3>> PolygonTriangles(const std::vector<CgalPoint>& ring) {
  const int n = static_cast<int>(ring.size());
  std::vector<std::array<int, 3>> triangles;
  if (n > 3 && n <= 16) {
    std::vector<std::tuple<int, int, int>> patch;
    PMP::triangulate_hole_polyline(ring, std::back_inserter(patch),
                                   CGAL::parameters::use_delaunay_triangulation(false));
    if (static_cast<int>(patch.size()) == n - 2) {
      for (const auto& [a, b, c] : patch) triangles.push_back({a, b, c});
      return triangles;
    }
  }
  for (int k = 2; k < n; ++k) triangles.push_back({0, k - 1, k});
  return triangles;
}

// A polygon soup straight into a TriMesh, every polygon by PolygonTriangles: the fallback when the soup is
// not a polygon mesh (non-manifold), where Surface_mesh cannot hold it.
TriMesh TriangulateSoup(const std::vector<CgalPoint>& points, const std::vector<Polygon>& polygons) {
  TriMesh mesh;
  mesh.V.resize(3, static_cast<Eigen::Index>(points.size()));
  for (size_t i = 0; i < points.size(); ++i) mesh.V.col(i) << points[i].x(), points[i].y(), points[i].z();
  std::vector<std::array<int, 3>> all;
  std::vector<CgalPoint> ring;
  for (const Polygon& p : polygons) {
    ring.clear();
    for (size_t v : p) ring.push_back(points[v]);
    for (const auto& [a, b, c] : PolygonTriangles(ring))
      all.push_back({static_cast<int>(p[static_cast<size_t>(a)]), static_cast<int>(p[static_cast<size_t>(b)]),
                     static_cast<int>(p[static_cast<size_t>(c)])});
  }
  mesh.F.resize(3, static_cast<Eigen::Index>(all.size()));
  for (size_t f = 0; f < all.size(); ++f)
    mesh.F.col(static_cast<Eigen::Index>(f)) << all[f][0], all[f][1], all[f][2];
  return mesh;
}

// CGAL's OFF header parser estimates a halfedge count in int from the counts (a float-to-int and a signed
// overflow for huge ones, found by the fuzz targets) and reads a binary file's counts unchecked, all before
// anything can look at them; its texture reader (ST) indexes a line by a colour count it computes only for
// coloured files. So the header is read as text first: the keyword (one of [C][N]OFF; none
// when the file starts with the vertex count, as CGAL allows), no BINARY, then the vertex, face and edge
// counts as whole numbers the file can hold (a vertex takes at least 6 bytes, a face 2; at most 2^28 edges).
// A count that is no number at all is left to CGAL's parser, which fails on it before that estimate.
void CheckOffHeaderText(const std::filesystem::path& file, double bytes) {
  const std::string name = file.string();
  std::ifstream in(file, std::ios::in | std::ios::binary);
  std::vector<std::string> tokens;
  for (std::string token; tokens.size() < 5 && in >> token;) {
    if (token[0] == '#') {
      std::getline(in, token);
      continue;
    }
    tokens.push_back(token);
  }
  if (tokens.empty()) return;  // CGAL fails on an empty file
  auto number = [](const std::string& token, double* v) {
    char* end = nullptr;
    *v = std::strtod(token.c_str(), &end);
    return end != token.c_str() && *end == '\0';
  };
  size_t first = 0;
  double v = 0;
  if (!number(tokens[0], &v)) {
    const std::string& keyword = tokens[0];
    size_t j = 0;
    if (j < keyword.size() && keyword[j] == 'C') ++j;
    if (j < keyword.size() && keyword[j] == 'N') ++j;
    if (keyword.substr(j) != "OFF")
      throw InputError(
          name + ": OFF header keyword \"" + OneLine(keyword.substr(0, 16)) +
          "\" is not one of OFF, COFF, NOFF, CNOFF (binary, textured ST, SKEL, 4OFF and nOFF files are not "
          "supported)");
    first = 1;
    if (tokens.size() > 1 && tokens[1].compare(0, 6, "BINARY") == 0)  // CGAL reads the letters only
      throw InputError(name + ": binary OFF files are not supported (write it as ASCII OFF)");
  }
  const char* what[3] = {"vertices", "faces", "edges"};
  const double limit[3] = {(bytes + 1) / 6, bytes / 2, static_cast<double>(1 << 28)};
  for (size_t c = 0; c < 3 && first + c < tokens.size(); ++c) {
    const std::string& token = tokens[first + c];
    if (!number(token, &v)) return;  // not a number: CGAL's parser fails on it
    if (!(v >= 0 && v == std::floor(v)))
      throw InputError(name + ": OFF header: " + what[c] + " count " + OneLine(token.substr(0, 32)) +
                       " is not a whole number");
    if (v > limit[c]) {
      char shown[64];  // %.0f: a count may have no long long
      std::snprintf(shown, sizeof shown, "%.0f", v);
      throw InputError(name + ": header declares " + shown + " " + what[c] + ", more than a " +
                       std::to_string(static_cast<long long>(bytes)) + "-byte file can hold");
    }
  }
}

// CGAL's ASCII OFF reader trusts the numbers it reads: it sizes its arrays from the header's counts, converts
// a face's vertex count and indices from double to size_t without a range check (undefined behaviour for
// 3.9e49 or -1) and sizes the face from that count before reading it, and in a coloured (C) file it reads a
// colour from entries a shorter line does not have. So the file is walked first exactly as CGAL's
// File_scanner_OFF walks it (its own header parser, comment skipper and number reader, one line per vertex
// and per face), and every number CGAL will convert is checked. Binary, SKEL, homogeneous (4OFF) and
// n-dimensional files are refused: no mesh source wts knows writes them.
void CheckOffFile(const std::filesystem::path& file, double bytes) {
  const std::string name = file.string();
  CheckOffHeaderText(file, bytes);
  std::ifstream in(file, std::ios::in | std::ios::binary);
  CGAL::File_header_OFF header(false);
  in >> header;
  if (!in) return;  // no header the reader accepts: it fails cleanly
  if (header.binary() || header.skel() || header.is_homogeneous() || header.n_dimensional() ||
      header.has_textures())
    throw InputError(
        name + ": binary, textured, SKEL, homogeneous (4OFF) and n-dimensional OFF files are not supported");
  const double vertices = static_cast<double>(header.size_of_vertices());
  const double faces = static_cast<double>(header.size_of_facets());
  auto too_many = [&](double declared, const char* what) {
    char shown[64];  // %.0f: a count may have no long long
    std::snprintf(shown, sizeof shown, "%.0f", declared);
    throw InputError(name + ": header declares " + shown + " " + what + ", more than a " +
                     std::to_string(static_cast<long long>(bytes)) + "-byte file can hold");
  };
  // Every vertex takes at least 6 bytes ("0 0 0\n", the last one without its newline), every face at least 2.
  if (vertices * 6 > bytes + 1) too_many(vertices, "vertices");
  if (faces * 2 > bytes) too_many(faces, "faces");
  const double offset = static_cast<double>(header.index_offset());
  const size_t coordinates = 3 + (header.has_normals() ? 3 : 0);  // (textured files: refused above)
  std::string line;
  std::vector<double> entries;
  // One line as File_scanner_OFF reads it: comment lines skipped, then the line up to '#', every number on
  // it.
  auto read_line = [&]() {
    in >> CGAL::skip_comment_OFF;
    line.clear();
    if (!std::getline(in, line)) return false;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream numbers(line);
    entries.clear();
    for (double d; numbers >> CGAL::IO::iformat(d);) entries.push_back(d);
    return true;
  };
  auto whole_in = [](double v, double lo, double hi) { return v >= lo && v < hi && v == std::floor(v); };
  // A coloured file's colour: the same number of values on every line (CGAL reads one from a line that has
  // none once an earlier line had one), an index into its 149-colour map, or RGB(A) as whole numbers in
  // [0, 255] or fractions in [0, 1] (CGAL converts them to unsigned char unchecked).
  long long colour_count = -1;
  auto check_colour = [&](const char* what, long long i, size_t first) {
    if (!header.has_colors()) return;
    const long long count = static_cast<long long>(entries.size()) - static_cast<long long>(first);
    const std::string where = name + ": " + what + " " + std::to_string(i);
    if (count != 0 && count != 1 && count != 3 && count != 4)
      throw InputError(where + ": " + std::to_string(std::max(count, 0LL)) +
                       " colour values after its numbers (a colour has 0, 1, 3 or 4)");
    if (colour_count >= 0 && count != colour_count)
      throw InputError(where + ": " + std::to_string(count) + " colour values where the lines before have " +
                       std::to_string(colour_count));
    colour_count = count;
    if (count == 1 && !whole_in(entries[first], 0, 149))
      throw InputError(where + ": colour index is not a whole number in [0, 148]");
    if (count >= 3) {
      const bool whole = std::floor(entries[first]) == entries[first] &&
                         std::floor(entries[first + 1]) == entries[first + 1] &&
                         std::floor(entries[first + 2]) == entries[first + 2];
      for (size_t k = first; k < first + 3; ++k)
        if (!(entries[k] >= 0.0 && entries[k] <= (whole ? 255.0 : 1.0)))
          throw InputError(where + ": colour value outside [0, 255] (whole numbers) or [0, 1] (fractions)");
    }
  };
  for (long long i = 0; i < static_cast<long long>(vertices); ++i) {
    if (!read_line()) return;  // the reader fails at the same place
    if (entries.size() < coordinates)
      throw InputError(name + ": vertex " + std::to_string(i) + " has " + std::to_string(entries.size()) +
                       " numbers, fewer than the " + std::to_string(coordinates) + " it needs");
    check_colour("vertex", i, coordinates);
  }
  colour_count = -1;
  for (long long f = 0; f < static_cast<long long>(faces); ++f) {
    if (!read_line()) return;
    const std::string where = name + ": face " + std::to_string(f);
    if (entries.empty()) throw InputError(where + ": no vertex count");
    if (!whole_in(entries[0], 0, static_cast<double>(entries.size())))
      throw InputError(where + ": vertex count is not a whole number of at most the " +
                       std::to_string(entries.size() - 1) + " numbers after it");
    const size_t n = static_cast<size_t>(entries[0]);
    for (size_t k = 1; k <= n; ++k)
      if (!whole_in(entries[k], offset, offset + vertices))
        throw InputError(where + ": vertex index is not a whole number in [0, " +
                         std::to_string(static_cast<long long>(vertices)) + ")");
    check_colour("face", f, n + 1);
  }
}

// A PLY property type: its size in bytes (0: not a PLY type) and kind.
struct PlyType {
  int size = 0;
  bool floating = false, is_signed = false;
};
PlyType PlyTypeOf(const std::string& t) {
  if (t == "char" || t == "int8") return {1, false, true};
  if (t == "uchar" || t == "uint8") return {1, false, false};
  if (t == "short" || t == "int16") return {2, false, true};
  if (t == "ushort" || t == "uint16") return {2, false, false};
  if (t == "int" || t == "int32") return {4, false, true};
  if (t == "uint" || t == "uint32") return {4, false, false};
  if (t == "float" || t == "float32") return {4, true, true};
  if (t == "double" || t == "float64") return {8, true, true};
  return {};
}
struct PlyProperty {
  bool list = false;
  PlyType count, value;  // count: a list's
};
struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> properties;
};

// CGAL's PLY reader sizes every list from the count it reads (casting a negative one to a huge size_t) and
// allocates before reading the items: a corrupt count became an allocation of gigabytes (found by the fuzz
// targets). So the body is walked first as the reader walks it, element by element and property by property
// (ASCII: one number a value, read with >> as CGAL does, so every value must be one whole number of its type;
// binary: the type's bytes), and every list count must be a whole number of at most 2^20 items that the rest
// of the file can hold. A file that ends before its last element is refused: at the end of the stream CGAL
// returns a count it never wrote (an uninitialised variable: a huge list).
void CheckPlyBody(const std::string& name, std::istream& in, const std::string& encoding,
                  const std::vector<PlyElement>& elements, double bytes) {
  const bool ascii = encoding == "ascii", big = encoding == "binary_big_endian";
  const double body = bytes - static_cast<double>(in.tellg());
  double used = 0;  // binary: bytes read so far
  std::string token;
  for (const PlyElement& e : elements) {
    for (long long item = 0; item < e.count; ++item) {
      for (const PlyProperty& p : e.properties) {
        const std::string where =
            name + ": PLY element " + OneLine(e.name.substr(0, 32)) + " " + std::to_string(item);
        // One value of type t.
        auto value = [&](const PlyType& t, double* v) {
          auto ended = [&] {
            throw InputError(where + ": the file ends before its last element (truncated)");
          };
          if (ascii) {
            if (!(in >> token)) ended();
            // Plain decimal numbers only (no hex, inf or nan, which CGAL's number reader takes differently),
            // integers within their type (CGAL's >> would wrap or fail): then CGAL reads the same values.
            char* end = nullptr;
            *v = std::strtod(token.c_str(), &end);
            const bool plain =
                token.find_first_not_of(t.floating ? "+-0123456789.eE" : "+-0123456789") == std::string::npos;
            const double lo = t.is_signed ? -std::ldexp(1.0, 8 * t.size - 1) : 0.0;
            const double hi =
                t.is_signed ? std::ldexp(1.0, 8 * t.size - 1) - 1 : std::ldexp(1.0, 8 * t.size) - 1;
            if (end == token.c_str() || *end != '\0' || !plain || (!t.floating && !(*v >= lo && *v <= hi)))
              throw InputError(where + ": \"" + OneLine(token.substr(0, 32)) + "\" is not a " +
                               (t.floating ? "decimal number" : "whole number of its type"));
            return true;
          }
          unsigned char b[8];
          if (!in.read(reinterpret_cast<char*>(b), t.size)) ended();
          used += t.size;
          if (t.floating) return true;  // a count is an integer type (header check)
          uint64_t u = 0;
          for (int k = 0; k < t.size; ++k) u |= uint64_t{b[big ? t.size - 1 - k : k]} << (8 * k);
          if (t.is_signed && t.size < 8 && (u >> (8 * t.size - 1)) != 0) u |= ~uint64_t{0} << (8 * t.size);
          *v = t.is_signed ? static_cast<double>(static_cast<int64_t>(u)) : static_cast<double>(u);
          return true;
        };
        double v = 0;
        if (!p.list) {
          value(p.value, &v);
          continue;
        }
        value(p.count, &v);
        const double left = ascii ? body : body - used;
        if (!(v >= 0 && v <= (1 << 20) && v * (ascii ? 2 : p.value.size) <= left + 1)) {
          char shown[64];
          std::snprintf(shown, sizeof shown, "%.0f", v);
          throw InputError(where + ": a list of " + shown + " items, more than the file holds");
        }
        const long long items = static_cast<long long>(v);
        for (long long k = 0; k < items; ++k) value(p.value, &v);
      }
    }
  }
}

// CGAL's OFF, PLY and binary STL readers size their arrays from the counts in the file's header before
// reading the body, so a corrupt count (e.g. 4e9 vertices) becomes a multi-gigabyte allocation. Reject counts
// that the file cannot possibly hold: every PLY element takes at least 2 bytes in any encoding, a binary STL
// triangle 50 (OFF: CheckOffFile).
void CheckDeclaredCounts(const std::filesystem::path& file, MeshFormat format) {
  const std::string name = file.string();
  std::error_code ec;
  const double bytes = static_cast<double>(std::filesystem::file_size(file, ec));
  if (ec) return;  // the reader reports unreadable files
  std::ifstream in(file, std::ios::in | std::ios::binary);
  auto fail = [&](double declared, const char* what) {
    char shown[64];  // %.0f: a count like 5e24 has no long long
    std::snprintf(shown, sizeof shown, "%.0f", declared);
    throw InputError(name + ": header declares " + shown + " " + what + ", more than a " +
                     std::to_string(static_cast<long long>(bytes)) + "-byte file can hold");
  };
  if (format == MeshFormat::Off) {
    CheckOffFile(file, bytes);
  } else if (format == MeshFormat::Ply) {
    // The header line by line, strictly (CGAL's reader looped on a garbled one, and added a property to its
    // last element without checking there was one): "ply", the format, then comment, obj_info, element
    // NAME COUNT, property TYPE NAME, property list TYPE TYPE NAME, up to end_header.
    std::string line;
    bool ended = false;
    int n = 0;
    std::string encoding;
    std::vector<PlyElement> elements;
    auto bad = [&](const std::string& why) {
      throw InputError(name + ": PLY header line " + std::to_string(n) + ": " + why);
    };
    while (!ended && std::getline(in, line)) {
      ++n;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      std::istringstream words(line);
      std::vector<std::string> w;
      for (std::string word; words >> word;) w.push_back(word);
      const std::string keyword = w.empty() ? "" : w[0];
      if (n == 1) {
        if (line != "ply") bad("expected \"ply\"");
      } else if (n == 2) {
        if (w.size() != 3 || keyword != "format" ||
            (w[1] != "ascii" && w[1] != "binary_little_endian" && w[1] != "binary_big_endian") ||
            w[2] != "1.0")
          bad("expected \"format ascii|binary_little_endian|binary_big_endian 1.0\"");
        encoding = w[1];
      } else if (keyword == "comment" || keyword == "obj_info") {
      } else if (keyword == "element") {
        if (w.size() != 3 || w[2].find_first_not_of("0123456789") != std::string::npos || w[2].size() > 18)
          bad("expected \"element NAME COUNT\"");
        const double count = std::stod(w[2]);
        if (count * 2 > bytes) fail(count, w[1].c_str());
        elements.push_back({w[1], static_cast<long long>(count), {}});
      } else if (keyword == "property") {
        if (elements.empty()) bad("property before any element");
        if (!(w.size() == 3 || (w.size() == 5 && w[1] == "list")))
          bad("expected \"property [list TYPE] TYPE NAME\"");
        PlyProperty property;
        property.list = w.size() == 5;
        property.value = PlyTypeOf(property.list ? w[3] : w[1]);
        if (property.value.size == 0)
          bad("unknown property type \"" + OneLine((property.list ? w[3] : w[1]).substr(0, 16)) + "\"");
        if (property.list) {
          property.count = PlyTypeOf(w[2]);
          if (property.count.size == 0 || property.count.floating)
            bad("a list's count type must be an integer type, not \"" + OneLine(w[2].substr(0, 16)) + "\"");
        }
        elements.back().properties.push_back(property);
      } else if (keyword == "end_header" && w.size() == 1) {
        ended = true;
      } else {
        bad("unknown keyword \"" + keyword.substr(0, 32) + "\"");
      }
    }
    if (!ended) throw InputError(name + ": PLY header without end_header");
    CheckPlyBody(name, in, encoding, elements, bytes);
  } else if (format == MeshFormat::Stl) {
    char header[84];
    if (in.read(header, 84) && std::string(header, 5) != "solid") {
      uint32_t triangles = 0;
      std::memcpy(&triangles, header + 80, 4);
      if (84.0 + 50.0 * triangles > bytes + 2) fail(triangles, "triangles");
    }
  }
}

// Parses `file` as a polygon soup. Returns false when CGAL's reader rejects it.
bool ReadSoup(const std::filesystem::path& file, MeshFormat format, std::vector<CgalPoint>* points,
              std::vector<Polygon>* polygons) {
  // Binary mode for all: binary PLY and STL need it, and it changes nothing for text on POSIX.
  std::ifstream in(file, std::ios::in | std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open for reading");
  const auto quiet = CGAL::parameters::verbose(false);
  switch (format) {
    case MeshFormat::Obj:
      return CGAL::IO::read_OBJ(in, *points, *polygons, quiet);
    case MeshFormat::Off:
      return CGAL::IO::read_OFF(in, *points, *polygons, quiet);
    case MeshFormat::Ply:
      return CGAL::IO::read_PLY(in, *points, *polygons, quiet);
    case MeshFormat::Stl: {
      // read_STL wants triangles; it also reports success on an empty file (caught below as "no faces").
      std::vector<Triangle> triangles;
      const bool ok = CGAL::IO::read_STL(in, *points, triangles, quiet);
      polygons->reserve(triangles.size());
      for (const Triangle& t : triangles) polygons->emplace_back(t.begin(), t.end());
      return ok;
    }
  }
  return false;
}

// Index and coordinate checks CGAL's readers do not all make; the repair functions assume a valid soup.
// `bounded`: coordinates within kMaxCoordinate too (off for ReadMeshVertices, whose caller scales them).
void CheckSoup(const std::string& name, const std::vector<CgalPoint>& points,
               const std::vector<Polygon>& polygons, bool bounded = true) {
  if (points.empty()) throw InputError(name + ": no vertices");
  if (polygons.empty()) throw InputError(name + ": no faces");
  for (size_t f = 0; f < polygons.size(); ++f)  // a face of 1 or 2 vertices made a Surface_mesh loop forever
    if (polygons[f].size() < 3)
      throw InputError(name + ": face " + std::to_string(f) + " has " + std::to_string(polygons[f].size()) +
                       " vertices (a face needs 3)");
  for (size_t i = 0; i < points.size(); ++i) {
    const CgalPoint& p = points[i];
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) {
      throw InputError(name + ": non-finite vertex coordinate");
    }
    // Finite but huge coordinates are no scene object and break FCL and libccd downstream.
    for (int k = 0; k < 3 && bounded; ++k)
      if (!(std::abs(p[k]) <= kMaxCoordinate))
        CheckedCoordinate(p[k], name + ": vertex " + std::to_string(i) + " " + "xyz"[k]);
  }
  for (size_t f = 0; f < polygons.size(); ++f) {
    for (size_t idx : polygons[f]) {
      if (idx >= points.size()) {
        throw InputError(name + ": face " + std::to_string(f) + " has vertex index " +
                         std::to_string(static_cast<long long>(idx)) + " out of range (" +
                         std::to_string(points.size()) + " vertices)");
      }
    }
  }
}

// Six times the signed volume enclosed by each connected component (divergence theorem, polygons fanned),
// indexed by component id (stored in `component`). Meaningful for closed components only.
std::vector<double> ComponentSixVolumes(
    SurfaceMesh& sm, SurfaceMesh::Property_map<SurfaceMesh::Face_index, std::size_t>& component) {
  component = sm.add_property_map<SurfaceMesh::Face_index, std::size_t>("f:wts_component").first;
  std::vector<double> six_volume(PMP::connected_components(sm, component), 0.0);
  for (SurfaceMesh::Face_index f : sm.faces()) {
    const auto h0 = sm.halfedge(f);
    const CgalKernel::Vector_3 p0 = sm.point(sm.source(h0)) - CGAL::ORIGIN;
    for (auto h = sm.next(h0); sm.target(h) != sm.source(h0); h = sm.next(h)) {
      const CgalKernel::Vector_3 a = sm.point(sm.source(h)) - CGAL::ORIGIN;
      const CgalKernel::Vector_3 b = sm.point(sm.target(h)) - CGAL::ORIGIN;
      six_volume[component[f]] += CGAL::scalar_product(p0, CGAL::cross_product(a, b));
    }
  }
  return six_volume;
}

// Flips every connected component of a closed mesh whose signed volume is negative. (PMP's
// orient_to_bound_a_volume also handles nested shells, but it assumes no self-intersection, which user
// meshes do not promise.)
void OrientComponentsOutward(SurfaceMesh& sm) {
  SurfaceMesh::Property_map<SurfaceMesh::Face_index, std::size_t> component;
  const std::vector<double> six_volume = ComponentSixVolumes(sm, component);
  for (std::size_t c = 0; c < six_volume.size(); ++c) {
    if (six_volume[c] >= 0.0) continue;
    std::vector<SurfaceMesh::Face_index> faces;
    for (SurfaceMesh::Face_index f : sm.faces()) {
      if (component[f] == c) faces.push_back(f);
    }
    PMP::reverse_face_orientations(faces, sm);
  }
  sm.remove_property_map(component);
}

// The halfedge structure polygon_soup_to_polygon_mesh built must be whole: a soup it accepted once gave
// a face whose halfedge cycle never closed, and walking it looped forever.
void CheckConnectivity(const std::string& name, const SurfaceMesh& sm) {
  if (!CGAL::is_valid_polygon_mesh(sm))
    throw InputError(name + ": the faces do not form a valid polygon mesh");
}

TriMesh ReadMeshUnchecked(const std::filesystem::path& file, MeshFormat format) {
  const std::string name = file.string();
  std::vector<CgalPoint> points;
  std::vector<Polygon> polygons;
  CheckDeclaredCounts(file, format);
  if (!ReadSoup(file, format, &points, &polygons)) {
    throw InputError(name + ": cannot parse as " + FormatName(format));
  }
  CheckSoup(name, points, polygons);
  // A soup that already is a closed polygon mesh is kept as it is (vertex order included, so that our own
  // files round-trip exactly, and components touching at a vertex, like a mug's handle bars, stay apart).
  if (PMP::is_polygon_soup_a_polygon_mesh(polygons)) {
    SurfaceMesh sm;
    PMP::polygon_soup_to_polygon_mesh(points, polygons, sm);
    CheckConnectivity(name, sm);
    if (CGAL::is_closed(sm)) {
      OrientComponentsOutward(sm);
      return FromSurfaceMesh(sm);
    }
  }
  // Merges duplicate points (STL is unindexed), drops degenerate and duplicate polygons and unused points.
  PMP::repair_polygon_soup(points, polygons);
  if (polygons.empty()) throw InputError(name + ": no faces (all degenerate)");
  // Consistent orientation across shared edges; duplicates points where the soup is not manifold.
  PMP::orient_polygon_soup(points, polygons);
  if (!PMP::is_polygon_soup_a_polygon_mesh(polygons)) return TriangulateSoup(points, polygons);
  SurfaceMesh sm;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, sm);
  CheckConnectivity(name, sm);
  if (CGAL::is_closed(sm)) OrientComponentsOutward(sm);
  return FromSurfaceMesh(sm);
}

template <typename Writer>
void WriteSoup(const TriMesh& mesh, const std::filesystem::path& file, Writer&& write) {
  const std::vector<CgalPoint> points = ToPoints(mesh.V);
  const std::vector<Triangle> triangles = ToTriangles(mesh.F);
  WriteAtomicWith(file, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::out | std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(file.string() + ": cannot open for writing");
    // ASCII for every format (CGAL's default stream mode) with 17 significant digits: doubles round-trip.
    if (!write(out, points, triangles, CGAL::parameters::stream_precision(17)) || !out.flush()) {
      throw IoError(file.string() + ": write failed");
    }
  });
}

}  // namespace

SurfaceMesh ToSurfaceMesh(const TriMesh& mesh) {
  CheckMeshValid(mesh, "ToSurfaceMesh");
  std::vector<CgalPoint> points = ToPoints(mesh.V);
  std::vector<Triangle> triangles = ToTriangles(mesh.F);
  // A non-manifold soup cannot be a Surface_mesh: orient_polygon_soup duplicates the offending vertices
  // (and may flip faces to make orientation consistent).
  if (!PMP::is_polygon_soup_a_polygon_mesh(triangles)) PMP::orient_polygon_soup(points, triangles);
  SurfaceMesh sm;
  PMP::polygon_soup_to_polygon_mesh(points, triangles, sm);
  return sm;
}

TriMesh FromSurfaceMesh(const SurfaceMesh& mesh) {
  // Vertex indices may have gaps (removed elements): compact them in iteration order.
  std::vector<int> index(mesh.number_of_vertices() + mesh.number_of_removed_vertices(), -1);
  TriMesh out;
  out.V.resize(3, static_cast<Eigen::Index>(mesh.number_of_vertices()));
  int n = 0;
  for (SurfaceMesh::Vertex_index v : mesh.vertices()) {
    const CgalPoint& p = mesh.point(v);
    out.V.col(n) << p.x(), p.y(), p.z();
    index[v.idx()] = n++;
  }
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> ring;
  std::vector<CgalPoint> points;
  for (SurfaceMesh::Face_index f : mesh.faces()) {
    ring.clear();
    points.clear();
    for (SurfaceMesh::Vertex_index v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
      ring.push_back(index[v.idx()]);
      points.push_back(mesh.point(v));
    }
    for (const auto& [a, b, c] : PolygonTriangles(points))
      triangles.push_back(
          {ring[static_cast<size_t>(a)], ring[static_cast<size_t>(b)], ring[static_cast<size_t>(c)]});
  }
  out.F.resize(3, static_cast<Eigen::Index>(triangles.size()));
  for (size_t t = 0; t < triangles.size(); ++t)
    out.F.col(static_cast<Eigen::Index>(t)) << triangles[t][0], triangles[t][1], triangles[t][2];
  return out;
}

TriMesh ReadMesh(const std::filesystem::path& file) {
  const std::string name = file.string();
  const MeshFormat format = FormatOrThrow(file);
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) throw InputError(name + ": file does not exist");
  if (!std::filesystem::is_regular_file(file, ec)) throw InputError(name + ": not a regular file");
  try {
    return ReadMeshUnchecked(file, format);
  } catch (const InputError&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw InputError(name + ": cannot parse as " + FormatName(format) + " (implausible element counts)");
  } catch (const std::exception& e) {
    throw InputError(name + ": cannot parse as " + FormatName(format) + " (" + OneLine(e.what()) + ")");
  }
}

Eigen::Matrix3Xd ReadMeshVertices(const std::filesystem::path& file) {
  const std::string name = file.string();
  const MeshFormat format = FormatOrThrow(file);
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) throw InputError(name + ": file does not exist");
  if (!std::filesystem::is_regular_file(file, ec)) throw InputError(name + ": not a regular file");
  try {
    std::vector<CgalPoint> points;
    std::vector<Polygon> polygons;
    CheckDeclaredCounts(file, format);
    if (!ReadSoup(file, format, &points, &polygons))
      throw InputError(name + ": cannot parse as " + FormatName(format));
    CheckSoup(name, points, polygons, false);
    std::vector<char> used(points.size(), 0);
    for (const Polygon& polygon : polygons)
      for (size_t v : polygon) used[v] = 1;
    Eigen::Matrix3Xd V(3, std::count(used.begin(), used.end(), 1));
    Eigen::Index n = 0;
    for (size_t i = 0; i < points.size(); ++i)
      if (used[i]) V.col(n++) << points[i].x(), points[i].y(), points[i].z();
    return V;
  } catch (const InputError&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw InputError(name + ": cannot parse as " + FormatName(format) + " (implausible element counts)");
  } catch (const std::exception& e) {
    throw InputError(name + ": cannot parse as " + FormatName(format) + " (" + OneLine(e.what()) + ")");
  }
}

void WriteMesh(const TriMesh& mesh, const std::filesystem::path& file) {
  const MeshFormat format = FormatOrThrow(file);
  CheckMeshValid(mesh, file.string());
  auto write = [&](auto&& writer) { WriteSoup(mesh, file, writer); };
  switch (format) {
    case MeshFormat::Obj:
      return write([](std::ostream& os, const auto& p, const auto& t, const auto& np) {
        return CGAL::IO::write_OBJ(os, p, t, np);
      });
    case MeshFormat::Off:
      return write([](std::ostream& os, const auto& p, const auto& t, const auto& np) {
        return CGAL::IO::write_OFF(os, p, t, np);
      });
    case MeshFormat::Ply:
      return write([](std::ostream& os, const auto& p, const auto& t, const auto& np) {
        return CGAL::IO::write_PLY(os, p, t, np);
      });
    case MeshFormat::Stl:
      return write([](std::ostream& os, const auto& p, const auto& t, const auto& np) {
        return CGAL::IO::write_STL(os, p, t, np);
      });
  }
}

// convex_hull_3 draws from CGAL's process-wide default random generator, so the order of the vertices and
// faces it returns depends on what ran before. Scenes must be a pure function of their seed: sort the
// vertices lexicographically, start every face at its smallest index (keeping its orientation), sort faces.
static TriMesh CanonicalOrder(const TriMesh& mesh) {
  const int n = mesh.NumVertices();
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return std::lexicographical_compare(mesh.V.col(a).data(), mesh.V.col(a).data() + 3, mesh.V.col(b).data(),
                                        mesh.V.col(b).data() + 3);
  });
  std::vector<int> new_index(n);
  TriMesh out;
  out.V.resize(3, n);
  for (int i = 0; i < n; ++i) {
    out.V.col(i) = mesh.V.col(order[i]);
    new_index[order[i]] = i;
  }
  std::vector<std::array<int, 3>> faces(mesh.NumFaces());
  for (int f = 0; f < mesh.NumFaces(); ++f) {
    std::array<int, 3> t{new_index[mesh.F(0, f)], new_index[mesh.F(1, f)], new_index[mesh.F(2, f)]};
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());  // a rotation keeps orientation
    faces[f] = t;
  }
  std::sort(faces.begin(), faces.end());
  out.F.resize(3, mesh.NumFaces());
  for (int f = 0; f < mesh.NumFaces(); ++f)
    out.F.col(f) = Eigen::Vector3i(faces[f][0], faces[f][1], faces[f][2]);
  return out;
}

TriMesh ConvexHull(const Eigen::Matrix3Xd& points) {
  if (!points.allFinite()) throw InputError("ConvexHull: non-finite point coordinate");
  const std::vector<CgalPoint> input = ToPoints(points);
  // Exact predicates: find 4 affinely independent points, or report the degenerate input.
  const size_t n = input.size();
  size_t i1 = 1, i2, i3;
  while (i1 < n && input[i1] == input[0]) ++i1;
  for (i2 = i1 + 1; i2 < n && CGAL::collinear(input[0], input[i1], input[i2]); ++i2) {
  }
  for (i3 = i2 + 1; i3 < n && CGAL::coplanar(input[0], input[i1], input[i2], input[i3]); ++i3) {
  }
  if (n < 4 || i3 >= n) {
    throw InputError("ConvexHull: need at least 4 non-coplanar points, got " + std::to_string(n) +
                     " points that are coplanar or fewer");
  }
  // Into a Surface_mesh: CGAL 5.5's indexed-triangle-set overload of convex_hull_3 orients some triangles of
  // coplanar facets inward (seen on a bottle's cap disk).
  SurfaceMesh sm;
  CGAL::convex_hull_3(input.begin(), input.end(), sm);
  return CanonicalOrder(FromSurfaceMesh(sm));
}

MeshReport InspectMesh(const TriMesh& mesh, bool check_self_intersection) {
  MeshReport report;
  if (mesh.Empty()) return report;
  CheckMeshValid(mesh, "InspectMesh");
  const std::vector<Triangle> triangles = ToTriangles(mesh.F);
  report.area = SurfaceArea(mesh);
  // A soup that is not a polygon mesh (an edge used twice in one direction, a non-manifold vertex) is
  // reported as neither closed nor outward: it has no consistent inside.
  if (!PMP::is_polygon_soup_a_polygon_mesh(triangles)) return report;
  const std::vector<CgalPoint> points = ToPoints(mesh.V);
  SurfaceMesh sm;
  PMP::polygon_soup_to_polygon_mesh(points, triangles, sm);
  report.area = PMP::area(sm);
  report.closed = CGAL::is_closed(sm);
  if (report.closed) {
    report.volume = PMP::volume(sm);
    // Outward: every connected component encloses a positive volume (a mug's handle and body each).
    SurfaceMesh::Property_map<SurfaceMesh::Face_index, std::size_t> component;
    const std::vector<double> six_volume = ComponentSixVolumes(sm, component);
    report.outward = std::all_of(six_volume.begin(), six_volume.end(), [](double v) { return v > 0.0; });
  }
  if (check_self_intersection) report.self_intersecting = PMP::does_self_intersect(sm);
  return report;
}

}  // namespace wts
