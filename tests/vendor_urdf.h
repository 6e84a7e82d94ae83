#pragma once
// A vendor-style robot description for the mesh collision tests: a shipped robot's URDF with every
// <collision> primitive exported as a mesh file of a ROS package <root>/<robot>_description:
// - urdf/<robot>.urdf: the shipped URDF, each collision's geometry replaced by a <mesh> whose filename is
//   package://<robot>_description/meshes/<link>_<k>.<ext> and whose scale is 0.001 on every axis;
// - meshes/<link>_<k>.<ext>: the primitive as a triangle mesh in millimetres (the scale brings it back to
//   metres), written as STL, OFF, OBJ and PLY in turn; every other mesh has the collision's <origin> baked
//   into its vertices (and the <origin> dropped), as vendors' meshes in the link frame.
// The primitives' meshes are inscribed polyhedra (icospheres, 24-sided prisms), so each hull lies inside its
// primitive; boxes are exact.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "geometry/mesh_io.h"
#include "geometry/shapes.h"
#include "robot/robot_model.h"

namespace wts_test {

struct VendorMesh {
  std::string link;
  int index = 0;               // position among the link's shapes
  std::filesystem::path file;  // the mesh file (millimetres)
  wts::Isometry3 X_LS;         // where the URDF places the mesh's frame in the link frame
  wts::LinkShape primitive;    // the shipped shape it replaces
  wts::TriMesh mesh;           // what the file holds, in metres
};

struct VendorRobot {
  std::filesystem::path root;  // holds the package folder <robot>_description (a package search directory)
  std::filesystem::path package;
  std::filesystem::path urdf;
  std::string xml;
  std::vector<VendorMesh> meshes;
};

inline wts::TriMesh PrimitiveMesh(const wts::LinkShape& s) {
  switch (s.type) {
    case wts::ShapeType::Sphere:
      return wts::MakeSphere(s.size.x(), 1);
    case wts::ShapeType::Cylinder:
      return wts::MakeCylinder(s.size.x(), s.size.y(), 24);
    case wts::ShapeType::Capsule:
      return wts::MakeCapsule(s.size.x(), s.size.y(), 12);
    case wts::ShapeType::Box:
      return wts::MakeBox(s.size);
    case wts::ShapeType::Convex:
      return s.hull->hull;
  }
  return {};
}

// Writes the package of the shipped robot `name` under `root` (see above).
inline VendorRobot WriteVendorRobot(const std::string& name, const std::filesystem::path& root) {
  namespace fs = std::filesystem;
  VendorRobot robot;
  robot.root = root;
  const std::string package = name + "_description";
  robot.package = root / package;
  fs::create_directories(robot.package / "urdf");
  fs::create_directories(robot.package / "meshes");
  robot.urdf = robot.package / "urdf" / (name + ".urdf");
  const wts::RobotModel primitives = wts::RobotModel::Shipped(name);
  const std::string xml = wts::RobotModel::ShippedUrdf(name);
  const char* const formats[] = {"stl", "off", "obj", "ply"};
  std::map<std::string, int> seen;  // collisions met so far per link
  std::string out;
  size_t pos = 0;
  for (int n = 0;; ++n) {
    const size_t begin = xml.find("<collision>", pos);
    if (begin == std::string::npos) break;
    const size_t end = xml.find("</collision>", begin) + std::string("</collision>").size();
    const size_t open = xml.rfind("<link name=\"", begin) + std::string("<link name=\"").size();
    const std::string link = xml.substr(open, xml.find('"', open) - open);
    VendorMesh mesh;
    mesh.link = link;
    mesh.index = seen[link]++;
    mesh.primitive = primitives.links()[primitives.LinkIndex(link)].shapes[mesh.index];
    const bool bake = n % 2 == 0;
    wts::TriMesh triangles = PrimitiveMesh(mesh.primitive);
    if (bake) triangles = triangles.Transformed(mesh.primitive.X_LS);
    mesh.mesh = triangles;
    triangles.V *= 1000.0;  // millimetres
    const std::string file_name = link + "_" + std::to_string(mesh.index) + "." + formats[n % 4];
    mesh.file = robot.package / "meshes" / file_name;
    mesh.X_LS = bake ? wts::Isometry3::Identity() : mesh.primitive.X_LS;
    wts::WriteMesh(triangles, mesh.file);
    const std::string element = xml.substr(begin, end - begin);
    std::string origin;
    const size_t o = element.find("<origin");
    if (!bake && o != std::string::npos) origin = element.substr(o, element.find("/>", o) + 2 - o);
    out += xml.substr(pos, begin - pos) + "<collision>" + origin + "<geometry><mesh filename=\"package://" +
           package + "/meshes/" + file_name + "\" scale=\"0.001 0.001 0.001\"/></geometry></collision>";
    pos = end;
    robot.meshes.push_back(mesh);
  }
  out += xml.substr(pos);
  robot.xml = out;
  FILE* f = std::fopen(robot.urdf.c_str(), "wb");
  EXPECT_NE(f, nullptr) << robot.urdf;
  if (f) {
    std::fwrite(out.data(), 1, out.size(), f);
    std::fclose(f);
  }
  return robot;
}

}  // namespace wts_test
